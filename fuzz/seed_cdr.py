"""Seeds corpus/cdr with real message payloads: the first three of each
topic of a ROS 1 bag (ROS 1 layout, via `rosbags`) and of MCAP files (CDR,
via `mcap`). Usage: python3 seed_cdr.py corpus/bag/tiny.bag corpus/mcap/tiny.mcap [demo.mcap ...]
"""
import sys
from collections import Counter
from pathlib import Path

out = Path(__file__).parent / "corpus" / "cdr"
out.mkdir(parents=True, exist_ok=True)
for src in map(Path, sys.argv[1:]):
    seen = Counter()
    if src.suffix == ".bag":
        from rosbags.rosbag1 import Reader

        with Reader(src) as r:
            msgs = [(c.topic, raw) for c, _, raw in r.messages()]
    else:
        from mcap.reader import make_reader

        with open(src, "rb") as f:
            msgs = [(ch.topic, m.data) for _, ch, m in make_reader(f).iter_messages()]
    for topic, data in msgs:
        if seen[topic] < 3:
            seen[topic] += 1
            name = f"{src.stem}_{topic.strip('/').replace('/', '_')}{seen[topic]}"
            (out / name).write_bytes(bytes(data))
    print(src, dict(seen))
