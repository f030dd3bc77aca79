<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>push_learning</name>
  <version>0.1.0</version>
  <description>Dataset collection in the simulator, training of CAP, FDE and PPE, and the evaluation (closed loop, Tables I-III, reports, model card): the learning side, apart from the runtime (push_planner).</description>
  <maintainer email="maintainers@push-unknown-objects.invalid">push maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>push_common</exec_depend>
  <exec_depend>push_planner</exec_depend>
  <exec_depend>push_perception</exec_depend>
  <exec_depend>push_sim</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-torch-pip</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
