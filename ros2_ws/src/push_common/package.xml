<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>push_common</name>
  <version>0.1.0</version>
  <description>What the packages share: the physical workspace's constants, configuration dataclasses as ROS parameters, how a node runs and stops on SIGINT/SIGTERM and the Fast DDS profile it takes.</description>
  <maintainer email="maintainers@push-unknown-objects.invalid">push maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
