<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>push_bringup</name>
  <version>0.1.0</version>
  <description>Bringing the pushing graph up (launch file, wheel-install launcher), MCAP recording and replay, and the ros2 command for the wheel install.</description>
  <maintainer email="maintainers@push-unknown-objects.invalid">push maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>push_common</exec_depend>
  <exec_depend>push_msgs</exec_depend>
  <exec_depend>push_sim</exec_depend>
  <exec_depend>push_perception</exec_depend>
  <exec_depend>push_planner</exec_depend>
  <exec_depend>push_learning</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-mcap-ros2-support-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
