#!/usr/bin/python3
"""A rospy peer for the `sweeper ros planner` test (Debian's /usr/bin/python3).

    ros_plan.py IN.json OUT.json TIMEOUT_S
        IN.json: {"map": {width, height, resolution, origin: [x, y], data},
                  "requests": [[sx, sy, gx, gy], ...],
                  "robot": [x, y], "goal": [x, y, yaw]}
        Publishes the map latched on /map and prints "ready"; waits for a
        line on stdin (the node has the map), then calls
        /move_base/make_plan for each request (frame map, tolerance 0), then
        broadcasts map -> base_link at "robot" on /tf and sends "goal" on
        /move_base_simple/goal until a plan from the robot comes on /plan.
        Writes {"plans": [[[x, y, yaw], ...], ...], "topic_plan": [...]}
        to OUT.json; exits 0 then, 1 on timeout.
"""
import json
import math
import sys
import threading
import time

import rospy
from geometry_msgs.msg import PoseStamped, TransformStamped
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan
from tf2_msgs.msg import TFMessage


def pose_stamped(x, y, yaw=0.0, frame="map"):
    p = PoseStamped()
    p.header.frame_id = frame
    p.header.stamp = rospy.Time.now()
    p.pose.position.x, p.pose.position.y = x, y
    p.pose.orientation.z = math.sin(yaw / 2.0)
    p.pose.orientation.w = math.cos(yaw / 2.0)
    return p


def poses_of(path):
    out = []
    for p in path.poses:
        q = p.pose.orientation
        yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
        out.append([p.pose.position.x, p.pose.position.y, yaw])
    return out


def main(inp, out, timeout_s):
    with open(inp) as f:
        spec = json.load(f)
    deadline = time.monotonic() + timeout_s
    rospy.init_node("sweeper_test_planner_client", anonymous=True, disable_signals=True)
    m = spec["map"]
    grid = OccupancyGrid()
    grid.header.frame_id = "map"
    grid.header.stamp = rospy.Time.now()
    grid.info.resolution = m["resolution"]
    grid.info.width, grid.info.height = m["width"], m["height"]
    grid.info.origin.position.x, grid.info.origin.position.y = m["origin"]
    grid.info.origin.orientation.w = 1.0
    grid.data = m["data"]
    map_pub = rospy.Publisher("/map", OccupancyGrid, queue_size=1, latch=True)
    map_pub.publish(grid)
    print("ready", flush=True)
    sys.stdin.readline()

    rospy.wait_for_service("/move_base/make_plan", timeout=max(1.0, deadline - time.monotonic()))
    make_plan = rospy.ServiceProxy("/move_base/make_plan", GetPlan)
    plans = []
    for sx, sy, gx, gy in spec["requests"]:
        r = make_plan(start=pose_stamped(sx, sy), goal=pose_stamped(gx, gy), tolerance=0.0)
        plans.append(poses_of(r.plan))

    got = threading.Event()
    result = {}
    rx, ry = spec["robot"]

    def on_plan(p):
        poses = poses_of(p)
        if poses and abs(poses[0][0] - rx) < 0.05 and abs(poses[0][1] - ry) < 0.05 and not got.is_set():
            result["topic_plan"] = poses
            got.set()

    rospy.Subscriber("/plan", Path, on_plan, queue_size=10)
    tf_pub = rospy.Publisher("/tf", TFMessage, queue_size=10)
    goal_pub = rospy.Publisher("/move_base_simple/goal", PoseStamped, queue_size=1)
    gx, gy, gyaw = spec["goal"]
    while not got.is_set():
        if time.monotonic() > deadline:
            return 1
        t = TransformStamped()
        t.header.frame_id = "map"
        t.header.stamp = rospy.Time.now()
        t.child_frame_id = "base_link"
        t.transform.translation.x, t.transform.translation.y = rx, ry
        t.transform.rotation.w = 1.0
        tf_pub.publish(TFMessage(transforms=[t]))
        time.sleep(0.1)
        goal_pub.publish(pose_stamped(gx, gy, gyaw))
        got.wait(0.5)
    with open(out, "w") as f:
        json.dump({"plans": plans, "topic_plan": result["topic_plan"]}, f)
    rospy.signal_shutdown("done")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    sys.exit(main(sys.argv[1], sys.argv[2], float(sys.argv[3])))
