"""Reads an MCAP file that sweeper wrote with two third-party readers and
checks it as a ROS 2 user's tools would see it:
python3 check_mcap.py RUN.mcap MAP.pgm

- `mcap` + `mcap-ros2-support`: every message decodes with its ros2msg schema;
- `rosbags` (AnyReader, ROS 2 typestore from the file's own schemas): every
  message deserializes;
- /map's data equals the saved PGM cell for cell (map_server's trinary
  reading: 254 free -> 0, 0 occupied -> 100, 205 unknown -> -1; the PGM's
  top row is the grid's last row);
- log times are monotonic per topic;
- the /tf tree is connected: every frame reaches `map`.
Prints one summary line; exits non-zero with the reason on failure.
"""
import sys
from collections import defaultdict
from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader


def read_pgm(path):
    data = Path(path).read_bytes()
    parts = []
    i = 0
    while len(parts) < 4:
        while data[i : i + 1].isspace():
            i += 1
        if data[i : i + 1] == b"#":
            while data[i : i + 1] != b"\n":
                i += 1
            continue
        j = i
        while not data[j : j + 1].isspace():
            j += 1
        parts.append(data[i:j])
        i = j
    w, h = int(parts[1]), int(parts[2])
    return w, h, data[i + 1 : i + 1 + w * h]


def main():
    mcap_path, pgm = sys.argv[1:3]
    counts = defaultdict(int)
    last = {}
    parents = {}
    grid = None
    with open(mcap_path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            t = channel.topic
            counts[t] += 1
            if t in last and message.log_time < last[t]:
                sys.exit(f"{t}: log time goes back at message {counts[t]}")
            last[t] = message.log_time
            if t in ("/tf", "/tf_static"):
                for tr in decoded.transforms:
                    parents[tr.child_frame_id] = tr.header.frame_id
            if t == "/map":
                grid = decoded
    n_rosbags = 0
    with AnyReader([Path(mcap_path)]) as r:
        for conn, ts, raw in r.messages():
            r.deserialize(raw, conn.msgtype)
            n_rosbags += 1
    total = sum(counts.values())
    if n_rosbags != total:
        sys.exit(f"rosbags read {n_rosbags} messages, mcap {total}")
    if grid is None:
        sys.exit("no /map message")
    w, h, pix = read_pgm(pgm)
    if (grid.info.width, grid.info.height) != (w, h):
        sys.exit(f"/map is {grid.info.width}x{grid.info.height}, the PGM {w}x{h}")
    lut = {254: 0, 0: 100, 205: -1}
    data = list(grid.data)
    bad = 0
    for row in range(h):
        for col in range(w):
            want = lut[pix[(h - 1 - row) * w + col]]
            if data[row * w + col] != want:
                bad += 1
    if bad:
        sys.exit(f"/map differs from the PGM in {bad} cells")
    for frame in parents:
        seen = set()
        f = frame
        while f in parents and f not in seen:
            seen.add(f)
            f = parents[f]
        if f != "map":
            sys.exit(f"tf frame {frame} does not reach map (stops at {f})")
    per_topic = " ".join(f"{t}={n}" for t, n in sorted(counts.items()))
    print(f"ok: {total} messages on {len(counts)} topics, map {w}x{h}, tf frames {sorted(parents)}")
    print(f"counts: {per_topic}")


if __name__ == "__main__":
    main()
