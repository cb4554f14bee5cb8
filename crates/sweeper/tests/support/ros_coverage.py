#!/usr/bin/python3
"""A rospy peer for the `sweeper ros coverage` test (Debian's /usr/bin/python3).

    ros_coverage.py MAP.yaml OUT.json X Y TIMEOUT_S
        Publishes the map_server map MAP.yaml latched on /map, read as ROS
        map_server reads a trinary map (here, not by sweeper): p = (255 - v)
        / 255 (v / 255 with negate), p > occupied_thresh -> 100, p <
        free_thresh -> 0, else -1; the image's bottom row first. Calls
        /make_coverage_plan (nav_msgs/GetPlan) with the start (X, Y) in the
        map frame, waits for the same path on the latched /coverage_plan,
        and writes both paths (x, y, yaw per pose) to OUT.json; exits 0 then,
        1 on timeout.
"""
import json
import math
import os
import sys
import threading

import rospy
import yaml
from geometry_msgs.msg import Pose, PoseStamped, Quaternion
from nav_msgs.msg import MapMetaData, OccupancyGrid, Path
from nav_msgs.srv import GetPlan


def read_pgm(path):
    with open(path, "rb") as f:
        data = f.read()
    fields, pos = [], 0
    while len(fields) < 4:
        while data[pos : pos + 1].isspace():
            pos += 1
        if data[pos : pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        end = pos
        while not data[end : end + 1].isspace():
            end += 1
        fields.append(data[pos:end])
        pos = end
    magic, w, h, maxval = fields[0], int(fields[1]), int(fields[2]), int(fields[3])
    if magic != b"P5" or maxval > 255:
        raise ValueError(f"{path}: not an 8-bit binary PGM")
    pixels = data[pos + 1 : pos + 1 + w * h]
    return w, h, pixels


def map_msg(yaml_path):
    with open(yaml_path) as f:
        y = yaml.safe_load(f)
    w, h, pix = read_pgm(os.path.join(os.path.dirname(yaml_path), y["image"]))
    occ, free, negate = float(y["occupied_thresh"]), float(y["free_thresh"]), int(y.get("negate", 0))
    values = []
    for v in range(256):
        p = v / 255.0 if negate else (255 - v) / 255.0
        values.append(100 if p > occ else 0 if p < free else -1)
    data = []
    for row in range(h - 1, -1, -1):
        data.extend(values[b] for b in pix[row * w : (row + 1) * w])
    m = OccupancyGrid()
    m.header.frame_id = "map"
    m.header.stamp = rospy.Time.now()
    ox, oy, oyaw = (float(v) for v in y["origin"])
    origin = Pose()
    origin.position.x, origin.position.y = ox, oy
    origin.orientation = Quaternion(0.0, 0.0, math.sin(oyaw / 2), math.cos(oyaw / 2))
    m.info = MapMetaData(map_load_time=m.header.stamp, resolution=float(y["resolution"]), width=w, height=h, origin=origin)
    m.data = data
    return m


def poses(path):
    out = []
    for p in path.poses:
        q = p.pose.orientation
        yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
        out.append([p.pose.position.x, p.pose.position.y, yaw])
    return out


def main(yaml_path, out, x, y, timeout_s):
    rospy.init_node("sweeper_test_coverage", anonymous=True, disable_signals=True)
    latest = {"path": None}
    got = threading.Condition()

    def on_plan(m):
        with got:
            latest["path"] = poses(m)
            got.notify_all()

    rospy.Subscriber("/coverage_plan", Path, on_plan, queue_size=2)
    pub = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
    pub.publish(map_msg(yaml_path))
    print("published", flush=True)
    try:
        rospy.wait_for_service("/make_coverage_plan", timeout=timeout_s)
        call = rospy.ServiceProxy("/make_coverage_plan", GetPlan)
        start = PoseStamped()
        start.header.frame_id = "map"
        start.pose.position.x, start.pose.position.y = x, y
        start.pose.orientation.w = 1.0
        # The node may not have the map yet: ask again until it has.
        deadline = rospy.Time.now() + rospy.Duration(timeout_s)
        while True:
            try:
                served = poses(call(start=start, goal=PoseStamped(), tolerance=0.0).plan)
                break
            except rospy.ServiceException as e:
                if "no map" not in str(e) or rospy.Time.now() > deadline:
                    raise
                rospy.sleep(0.2)
        with got:
            ok = got.wait_for(lambda: latest["path"] == served, timeout=timeout_s)
    except (rospy.ROSException, rospy.ServiceException) as e:
        print(f"failed: {e}", flush=True)
        return 1
    with open(out, "w") as f:
        json.dump({"service": served, "topic": latest["path"], "topic_matches": ok}, f)
    rospy.signal_shutdown("done")
    return 0 if ok else 1


if __name__ == "__main__":
    if len(sys.argv) != 6:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])))
