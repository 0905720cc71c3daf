<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>simulation_interfaces</name>
  <!-- The wire layout of simulation_interfaces 1.6.1 (ROS 2 Kilted; Jazzy ships 1.5.1),
       written for fluidrig from the standard's field lists, for distributions that lack
       the package. -->
  <version>1.6.1</version>
  <description>ROS 2 standard interfaces for simulator control (the layout fluidrig speaks), as an ordinary ament package.</description>
  <maintainer email="fluidrig@example.invalid">fluidrig</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
