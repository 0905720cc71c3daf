<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>fluidrig</name>
  <!-- Kept equal to the cargo workspace's version (tests/install.rs checks it). -->
  <version>0.1.0</version>
  <description>SPH water coupled with rigid bodies, as a ROS 2 node written in Rust (ros2-client over RustDDS): the fluid as sensor_msgs/PointCloud2, bodies on /tf, simulation_interfaces services, rosbag2 recording.</description>
  <maintainer email="fluidrig@example.invalid">fluidrig</maintainer>
  <license>MIT OR Apache-2.0</license>

  <!-- Built by cargo and installed by `tools/install.sh PREFIX`. No colcon build type
       fits a cargo workspace without a package at its root (ament_cargo wants one), so
       the build type says what builds it: colcon lists the package and skips its build
       with a warning. Being a package root, this folder also hides
       interfaces/simulation_interfaces from colcon's crawl: build that one by naming
       its folder to colcon build (the README has the command).
       The node links no ROS library and serialises its messages itself, so no message
       package is among its run dependencies; clients calling its services need
       simulation_interfaces (its source is installed under share/fluidrig/interfaces/),
       and rviz2 or rclpy clients of its topics sensor_msgs, geometry_msgs, tf2_msgs and
       rosgraph_msgs, which they bring themselves. -->
  <buildtool_depend>cargo</buildtool_depend>

  <!-- What share/fluidrig/launch/fluidrig.launch.py uses: `ros2 launch`, the launch
       library and ament_index_python to find this package, and rviz2 (started unless
       rviz:=false). -->
  <exec_depend>ros2launch</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rviz2</exec_depend>

  <export>
    <build_type>cargo</build_type>
  </export>
</package>
