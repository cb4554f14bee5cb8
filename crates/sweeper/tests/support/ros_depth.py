#!/usr/bin/python3
"""A rospy camera for the `sweeper ros depth2scan` test (Debian's /usr/bin/python3).

    ros_depth.py IMAGE_TOPIC INFO_TOPIC W H FX FY CX CY OUT.json TIMEOUT_S FRAME...
        Each FRAME is ENCODING:RAW_FILE (16UC1: little-endian uint16
        millimetres; 32FC1: little-endian float32 metres), W x H row-major.
        For each frame in turn, publishes the image with its camera_info (the
        same stamp, a new one each time, 5 times a second) until a scan with
        one of those stamps arrives on /scan. Writes the scans to OUT.json
        ({"scans": [...]}, no return = null); exits 0 then, 1 on timeout.
"""
import json
import math
import sys
import threading
import time

import rospy
from sensor_msgs.msg import CameraInfo, Image, LaserScan


def finite_or_none(v):
    return v if math.isfinite(v) else None


def main(argv):
    image_topic, info_topic = argv[1], argv[2]
    w, h = int(argv[3]), int(argv[4])
    fx, fy, cx, cy = (float(v) for v in argv[5:9])
    out, timeout_s = argv[9], float(argv[10])
    frames = [f.split(":", 1) for f in argv[11:]]

    rospy.init_node("sweeper_test_camera", anonymous=True, disable_signals=True)
    image_pub = rospy.Publisher(image_topic, Image, queue_size=10)
    info_pub = rospy.Publisher(info_topic, CameraInfo, queue_size=10)
    lock = threading.Lock()
    want = {"stamps": set(), "scan": None}
    got = threading.Event()

    def on_scan(m):
        with lock:
            key = (m.header.stamp.secs, m.header.stamp.nsecs)
            if key in want["stamps"] and want["scan"] is None:
                want["scan"] = {
                    "stamp": [key[0], key[1]],
                    "frame_id": m.header.frame_id,
                    "angle_min": m.angle_min,
                    "angle_max": m.angle_max,
                    "angle_increment": m.angle_increment,
                    "scan_time": m.scan_time,
                    "range_min": m.range_min,
                    "range_max": m.range_max,
                    "ranges": [finite_or_none(r) for r in m.ranges],
                }
                got.set()

    rospy.Subscriber("/scan", LaserScan, on_scan, queue_size=10)
    print("ready", flush=True)
    deadline = time.monotonic() + timeout_s
    scans = []
    for k, (encoding, path) in enumerate(frames):
        with open(path, "rb") as f:
            data = f.read()
        bpp = 2 if encoding == "16UC1" else 4
        assert len(data) == w * h * bpp, (path, len(data))
        with lock:
            want["stamps"] = set()
            want["scan"] = None
        got.clear()
        n = 0
        while not got.is_set():
            if time.monotonic() > deadline:
                return 1
            # A stamp with nanoseconds, so the node must copy it exactly.
            stamp = rospy.Time(100 * (k + 1) + n, 123456789)
            n += 1
            with lock:
                want["stamps"].add((stamp.secs, stamp.nsecs))
            info = CameraInfo()
            info.header.stamp = stamp
            info.header.frame_id = "camera_depth_optical_frame"
            info.width, info.height = w, h
            info.distortion_model = "plumb_bob"
            info.D = [0.0] * 5
            info.K = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
            info.R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
            info.P = [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
            img = Image()
            img.header = info.header
            img.width, img.height = w, h
            img.encoding = encoding
            img.is_bigendian = 0
            img.step = w * bpp
            img.data = data
            info_pub.publish(info)
            image_pub.publish(img)
            got.wait(0.2)
        with lock:
            scans.append(want["scan"])
    with open(out, "w") as f:
        json.dump({"scans": scans}, f)
    rospy.signal_shutdown("done")
    return 0


if __name__ == "__main__":
    if len(sys.argv) < 12:
        sys.exit(__doc__)
    sys.exit(main(sys.argv))
