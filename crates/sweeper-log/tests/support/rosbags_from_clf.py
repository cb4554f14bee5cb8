"""Writes a CARMEN log's scans and odometry as a ROS 1 bag and a ROS 2 MCAP
recording with the third-party `rosbags` package (not with sweeper), for
sweeper's tests: python3 rosbags_from_clf.py LOG.clf OUT.bag OUT_ROSBAG2_DIR

FLASER lines only (as intel910_odom.clf has them): each becomes a
sensor_msgs/LaserScan on /scan (180 beams from -90 deg, 1 deg apart, 80 m
maximum range: the CARMEN convention sweeper reads), a nav_msgs/Odometry on
/odom and odom -> base_link on /tf at the same stamp; base_link -> laser
(identity) once on /tf_static, latched in the bag (as tf2's static
broadcaster latches it, and `rosbag record` stores it), so `rosbag play`
latches it too. Stamps are taken from the log's decimal text exactly. An
optional fourth argument keeps only the first N scans; OUT_ROSBAG2_DIR `-`
writes the ROS 1 bag only.
"""
import math
import sys

import numpy as np
from rosbags.rosbag1 import Writer as Bag1Writer
from rosbags.rosbag2 import StoragePlugin, Writer as Bag2Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore


def stamp(text):
    sec, _, frac = text.partition(".")
    return int(sec), int((frac + "000000000")[:9])


def read_clf(path):
    out = []
    with open(path) as f:
        for line in f:
            tok = line.split()
            if not tok or tok[0] != "FLASER":
                continue
            n = int(tok[1])
            ranges = [float(v) for v in tok[2 : 2 + n]]
            rest = tok[2 + n :]
            odom = tuple(float(v) for v in rest[3:6])
            out.append((stamp(rest[6]), ranges, odom))
    return out


def messages(ts, ros1, scans):
    T = ts.types
    Time = T["builtin_interfaces/msg/Time"]

    def header(st, frame, seq):
        kw = dict(stamp=Time(sec=st[0], nanosec=st[1]), frame_id=frame)
        if ros1:
            kw["seq"] = seq
        return T["std_msgs/msg/Header"](**kw)

    def quat(yaw):
        return T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))

    def vec(x, y, z):
        return T["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)

    def tf(st, parent, child, x, y, yaw):
        return T["tf2_msgs/msg/TFMessage"](
            transforms=[
                T["geometry_msgs/msg/TransformStamped"](
                    header=header(st, parent, 0),
                    child_frame_id=child,
                    transform=T["geometry_msgs/msg/Transform"](translation=vec(x, y, 0.0), rotation=quat(yaw)),
                )
            ]
        )

    inc = math.pi / 180
    first = scans[0][0]
    yield "/tf_static", "tf2_msgs/msg/TFMessage", first, tf(first, "base_link", "laser", 0.0, 0.0, 0.0)
    for seq, (st, ranges, (x, y, yaw)) in enumerate(scans):
        odom = T["nav_msgs/msg/Odometry"](
            header=header(st, "odom", seq),
            child_frame_id="base_link",
            pose=T["geometry_msgs/msg/PoseWithCovariance"](
                pose=T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0), orientation=quat(yaw)
                ),
                covariance=np.zeros(36),
            ),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](
                twist=T["geometry_msgs/msg/Twist"](linear=vec(0.0, 0.0, 0.0), angular=vec(0.0, 0.0, 0.0)),
                covariance=np.zeros(36),
            ),
        )
        yield "/odom", "nav_msgs/msg/Odometry", st, odom
        yield "/tf", "tf2_msgs/msg/TFMessage", st, tf(st, "odom", "base_link", x, y, yaw)
        scan = T["sensor_msgs/msg/LaserScan"](
            header=header(st, "laser", seq),
            angle_min=-math.pi / 2,
            angle_max=-math.pi / 2 + inc * (len(ranges) - 1),
            angle_increment=inc,
            time_increment=0.0,
            scan_time=0.0,
            range_min=0.0,
            range_max=80.0,
            ranges=np.array(ranges, dtype=np.float32),
            intensities=np.array([], dtype=np.float32),
        )
        yield "/scan", "sensor_msgs/msg/LaserScan", st, scan


def typestore(store):
    ts = get_typestore(store)
    if "tf2_msgs/msg/TFMessage" not in ts.types:
        ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"))
    return ts


def main():
    clf, bag_path, mcap_dir = sys.argv[1:4]
    scans = read_clf(clf)
    if len(sys.argv) > 4:
        scans = scans[: int(sys.argv[4])]
    ts1 = typestore(Stores.ROS1_NOETIC)
    with Bag1Writer(bag_path) as w:
        conns = {}
        for topic, typ, st, msg in messages(ts1, True, scans):
            if topic not in conns:
                latching = 1 if topic == "/tf_static" else None
                conns[topic] = w.add_connection(topic, typ, typestore=ts1, latching=latching)
            w.write(conns[topic], st[0] * 10**9 + st[1], ts1.serialize_ros1(msg, typ))
    if mcap_dir == "-":
        return
    ts2 = typestore(Stores.ROS2_HUMBLE)
    with Bag2Writer(mcap_dir, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {}
        for topic, typ, st, msg in messages(ts2, False, scans):
            if topic not in conns:
                conns[topic] = w.add_connection(topic, typ, typestore=ts2)
            w.write(conns[topic], st[0] * 10**9 + st[1], ts2.serialize_cdr(msg, typ))


if __name__ == "__main__":
    main()
