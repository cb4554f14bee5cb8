<!--
  The TurtleBot 2 gmapping demo (turtlebot_navigation's gmapping_demo.launch:
  Kobuki + Kinect, 3dsensor.launch, gmapping.launch.xml, move_base) with
  sweeper's nodes where the demo starts depthimage_to_laserscan and
  slam_gmapping: the same node names, topics, frames and parameter values,
  plus sweeper's coverage planner on the map.

    ROS_PACKAGE_PATH=/path/to/sweeper/crates/sweeper-ros:$ROS_PACKAGE_PATH \
      roslaunch sweeper_ros turtlebot_gmapping_sweeper.launch

  `sweeper` must be on PATH, or given as sweeper:=/path/to/sweeper.
  bringup:=false starts sweeper's nodes only (the robot's drivers and
  move_base running already, or a bag played by rosbag play with its clock).
-->
<launch>
  <arg name="sweeper" default="$(optenv SWEEPER sweeper)"/>
  <arg name="bringup" default="true"/>
  <arg name="scan_topic" default="/scan"/>
  <arg name="base_frame" default="base_footprint"/>
  <arg name="odom_frame" default="odom"/>
  <arg name="camera" default="camera"/>

  <!-- What the demo starts besides: the Kinect without the package's
       depth-to-scan (sweeper's below), and move_base. The base runs as for
       the demo (roslaunch turtlebot_bringup minimal.launch). -->
  <include if="$(arg bringup)" file="$(find turtlebot_bringup)/launch/3dsensor.launch">
    <arg name="rgb_processing" value="false"/>
    <arg name="depth_registration" value="false"/>
    <arg name="depth_processing" value="false"/>
    <arg name="scan_processing" value="false"/>
    <arg name="scan_topic" value="$(arg scan_topic)"/>
  </include>
  <include if="$(arg bringup)" file="$(find turtlebot_navigation)/launch/includes/move_base.launch.xml"/>

  <!-- depthimage_to_laserscan, as 3dsensor.launch configures it. -->
  <node pkg="sweeper_ros" type="sweeper_node" name="depthimage_to_laserscan" ns="$(arg camera)"
        args="depth2scan" output="screen">
    <env name="SWEEPER" value="$(arg sweeper)"/>
    <param name="scan_height" value="10"/>
    <param name="output_frame_id" value="$(arg camera)_depth_frame"/>
    <param name="range_min" value="0.45"/>
    <remap from="image" to="/$(arg camera)/depth/image_raw"/>
    <remap from="camera_info" to="/$(arg camera)/depth/camera_info"/>
    <remap from="scan" to="$(arg scan_topic)"/>
  </node>

  <!-- slam_gmapping, with gmapping.launch.xml's parameters. Those sweeper's
       filter does not use (xmin ... lasamplestep) are reported and ignored. -->
  <node pkg="sweeper_ros" type="sweeper_node" name="slam_gmapping" args="slam" output="screen">
    <env name="SWEEPER" value="$(arg sweeper)"/>
    <param name="base_frame" value="$(arg base_frame)"/>
    <param name="odom_frame" value="$(arg odom_frame)"/>
    <param name="map_update_interval" value="5.0"/>
    <param name="maxUrange" value="6.0"/>
    <param name="maxRange" value="8.0"/>
    <param name="sigma" value="0.05"/>
    <param name="kernelSize" value="1"/>
    <param name="lstep" value="0.05"/>
    <param name="astep" value="0.05"/>
    <param name="iterations" value="5"/>
    <param name="lsigma" value="0.075"/>
    <param name="ogain" value="3.0"/>
    <param name="lskip" value="0"/>
    <param name="minimumScore" value="200"/>
    <param name="srr" value="0.01"/>
    <param name="srt" value="0.02"/>
    <param name="str" value="0.01"/>
    <param name="stt" value="0.02"/>
    <param name="linearUpdate" value="0.5"/>
    <param name="angularUpdate" value="0.436"/>
    <param name="temporalUpdate" value="-1.0"/>
    <param name="resampleThreshold" value="0.5"/>
    <param name="particles" value="80"/>
    <param name="xmin" value="-1.0"/>
    <param name="ymin" value="-1.0"/>
    <param name="xmax" value="1.0"/>
    <param name="ymax" value="1.0"/>
    <param name="delta" value="0.05"/>
    <param name="llsamplerange" value="0.01"/>
    <param name="llsamplestep" value="0.01"/>
    <param name="lasamplerange" value="0.005"/>
    <param name="lasamplestep" value="0.005"/>
    <remap from="scan" to="$(arg scan_topic)"/>
  </node>

  <!-- sweeper's coverage planner on the map: rosservice call
       /make_coverage_plan (nav_msgs/GetPlan, goal ignored). The robot radius is
       move_base's (turtlebot_navigation's costmap_common_params.yaml: 0.20,
       Kobuki 0.18 plus a margin). -->
  <node pkg="sweeper_ros" type="sweeper_node" name="sweeper_coverage" args="coverage" output="screen">
    <env name="SWEEPER" value="$(arg sweeper)"/>
    <param name="robot_radius" value="0.20"/>
  </node>
</launch>
