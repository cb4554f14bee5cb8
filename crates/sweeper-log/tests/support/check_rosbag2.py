"""Opens a rosbag2 folder that sweeper wrote with the third-party `rosbags`
package's rosbag2 reader (metadata.yaml first, then its MCAP file), as
`ros2 bag info` / `ros2 bag play` would: python3 check_rosbag2.py DIR

Checks that every message deserializes (typestore from the file's own
schemas), that the per-topic counts, the total and the time span in
metadata.yaml are those of the messages, and prints `topic=count` pairs.
"""
import sys
from collections import Counter
from pathlib import Path

from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader


def main():
    path = Path(sys.argv[1])
    with Reader(path) as r:
        meta = {c.topic: c.msgcount for c in r.connections}
        total, start, end = r.message_count, r.start_time, r.end_time
    counts = Counter()
    first = last = None
    with AnyReader([path]) as r:
        for conn, ts, raw in r.messages():
            r.deserialize(raw, conn.msgtype)
            counts[conn.topic] += 1
            first = ts if first is None else min(first, ts)
            last = ts if last is None else max(last, ts)
    if dict(counts) != meta:
        sys.exit(f"metadata.yaml counts {meta}, the file holds {dict(counts)}")
    if sum(counts.values()) != total:
        sys.exit(f"metadata.yaml says {total} messages, read {sum(counts.values())}")
    # rosbags' end_time is one past the last stamp.
    if (first, last + 1) != (start, end):
        sys.exit(f"metadata.yaml spans {start}..{end}, the messages {first}..{last}")
    print("ok: " + " ".join(f"{t}={n}" for t, n in sorted(counts.items())))


if __name__ == "__main__":
    main()
