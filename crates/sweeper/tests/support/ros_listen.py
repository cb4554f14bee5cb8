#!/usr/bin/python3
"""A rospy peer for the `sweeper ros` tests (run with Debian's /usr/bin/python3).

    ros_listen.py map OUT.json LAST_STAMP TIMEOUT_S
        Subscribes /map and /tf. Writes the first map whose header stamp is
        LAST_STAMP (the last scan's), whether map -> odom was seen on /tf,
        whether the dynamic_map service returns that same map, and what a
        subscriber to /map_metadata that comes after it gets (latched), to
        OUT.json; exits 0 then, 1 on timeout.

    ros_listen.py badmd5 TOPIC
        Publishes sensor_msgs/LaserScan on TOPIC at 2 Hz with a wrong md5sum
        (another version of the definition under the same type name), until
        stopped.

    ros_listen.py scans_then_tf DELAY_S DURATION_S [odom]
        Publishes 180-beam scans (frame laser, stamped now) on /scan at 5 Hz
        for DURATION_S; from DELAY_S on, also odom -> base_link and
        base_link -> laser (identity) on /tf at 20 Hz, or with `odom` the
        odometry as nav_msgs/Odometry on /odom instead of odom -> base_link.
        Exits 0 at the end.
"""
import json
import sys
import threading

import rospy
from nav_msgs.msg import OccupancyGrid
from tf2_msgs.msg import TFMessage


def listen_map(out, last_stamp, timeout_s):
    done = threading.Event()
    state = {"map_to_odom": 0, "maps": 0}

    def on_tf(m):
        for t in m.transforms:
            if t.header.frame_id.lstrip("/") == "map" and t.child_frame_id.lstrip("/") == "odom":
                state["map_to_odom"] += 1

    def on_map(m):
        state["maps"] += 1
        stamp = m.header.stamp.to_sec()
        if abs(stamp - last_stamp) > 1e-4 or done.is_set():
            return
        state["final"] = m
        state["result"] = {
            "frame_id": m.header.frame_id,
            "stamp": stamp,
            "width": m.info.width,
            "height": m.info.height,
            "resolution": m.info.resolution,
            "origin": [m.info.origin.position.x, m.info.origin.position.y],
            "data": list(m.data),
            "map_to_odom_seen": state["map_to_odom"],
            "maps_seen": state["maps"],
        }
        done.set()

    rospy.init_node("sweeper_test_listener", anonymous=True, disable_signals=True)
    rospy.Subscriber("/tf", TFMessage, on_tf, queue_size=100)
    rospy.Subscriber("/map", OccupancyGrid, on_map, queue_size=2)
    print("ready", flush=True)
    ok = done.wait(timeout_s)
    if ok:
        from nav_msgs.msg import MapMetaData
        from nav_msgs.srv import GetMap

        final, result = state["final"], state["result"]
        rospy.wait_for_service("/dynamic_map", timeout=30)
        served = rospy.ServiceProxy("/dynamic_map", GetMap)().map
        result["dynamic_map_equal"] = (
            served.info.width == final.info.width
            and served.info.height == final.info.height
            and list(served.data) == list(final.data)
        )
        late = rospy.wait_for_message("/map_metadata", MapMetaData, timeout=30)
        result["late_metadata"] = [late.width, late.height]
        with open(out, "w") as f:
            json.dump(result, f)
    rospy.signal_shutdown("done")
    return 0 if ok else 1


def publish_bad_md5(topic):
    from sensor_msgs.msg import LaserScan

    class OtherLaserScan(LaserScan):
        _md5sum = "0123456789abcdef0123456789abcdef"

    rospy.init_node("sweeper_test_bad_md5", anonymous=True)
    pub = rospy.Publisher(topic, OtherLaserScan, queue_size=1)
    print("ready", flush=True)
    rate = rospy.Rate(2)
    while not rospy.is_shutdown():
        pub.publish(OtherLaserScan())
        rate.sleep()
    return 0


def scans_then_tf(delay_s, duration_s, odom_topic):
    import math

    from geometry_msgs.msg import TransformStamped
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import LaserScan

    rospy.init_node("sweeper_test_scans", anonymous=True)
    scans = rospy.Publisher("/scan", LaserScan, queue_size=10)
    tf = rospy.Publisher("/tf", TFMessage, queue_size=10)
    odom = rospy.Publisher("/odom", Odometry, queue_size=10)
    print("ready", flush=True)
    t0 = rospy.Time.now()
    rate = rospy.Rate(20)
    tick = 0
    while not rospy.is_shutdown() and (rospy.Time.now() - t0).to_sec() < duration_s:
        now = rospy.Time.now()
        if (now - t0).to_sec() >= delay_s:
            edges = []
            if odom_topic:
                o = Odometry()
                o.header.stamp = now
                o.header.frame_id = "odom"
                o.child_frame_id = "base_link"
                o.pose.pose.orientation.w = 1.0
                odom.publish(o)
            for parent, child in (("odom", "base_link"), ("base_link", "laser"))[1 if odom_topic else 0 :]:
                t = TransformStamped()
                t.header.stamp = now
                t.header.frame_id = parent
                t.child_frame_id = child
                t.transform.rotation.w = 1.0
                edges.append(t)
            tf.publish(TFMessage(transforms=edges))
        if tick % 4 == 0:
            m = LaserScan()
            m.header.stamp = now
            m.header.frame_id = "laser"
            m.angle_min = -math.pi / 2
            m.angle_increment = math.pi / 180
            m.angle_max = m.angle_min + 179 * m.angle_increment
            m.range_min = 0.0
            m.range_max = 80.0
            m.ranges = [2.0 + 0.01 * (i % 7) for i in range(180)]
            scans.publish(m)
        tick += 1
        rate.sleep()
    return 0


if __name__ == "__main__":
    if len(sys.argv) in (4, 5) and sys.argv[1] == "scans_then_tf":
        sys.exit(scans_then_tf(float(sys.argv[2]), float(sys.argv[3]), sys.argv[4:] == ["odom"]))
    if len(sys.argv) == 3 and sys.argv[1] == "badmd5":
        sys.exit(publish_bad_md5(sys.argv[2]))
    if len(sys.argv) == 5 and sys.argv[1] == "map":
        sys.exit(listen_map(sys.argv[2], float(sys.argv[3]), float(sys.argv[4])))
    sys.exit(__doc__)
