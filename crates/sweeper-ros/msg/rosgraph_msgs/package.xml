<?xml version="1.0"?>
<package format="2">
  <name>rosgraph_msgs</name>
  <version>0.0.0</version>
  <description>Copies of the ROS 1 rosgraph_msgs definitions sweeper-ros uses (see ../README.md).</description>
  <maintainer email="none@example.invalid">sweeper</maintainer>
  <license>BSD</license>
</package>
