<?xml version="1.0"?>
<!-- Makes this folder a ROS 1 package, so roslaunch finds sweeper's nodes
     (scripts/sweeper_node) and launch files: put the folder on
     ROS_PACKAGE_PATH (or link it into a catkin workspace's src/). The
     message folders under msg/ are build inputs of the Rust crate, not ROS
     packages: a package's subfolders are not searched for packages. -->
<package format="2">
  <name>sweeper_ros</name>
  <version>0.1.0</version>
  <description>sweeper's ROS 1 nodes (sweeper ros slam, coverage, ...) for roslaunch</description>
  <maintainer email="sweeper@example.org">sweeper developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
</package>
