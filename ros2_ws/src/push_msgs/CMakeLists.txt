cmake_minimum_required(VERSION 3.8)
project(push_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Push.msg"
  "msg/ContactFeatures.msg"
  "msg/ObjectObservation.msg"
  "msg/ObjectMask.msg"
  "msg/Episode.msg"
  "msg/ExecutedPush.msg"
  "action/ExecutePush.action"
  "action/PushToPose.action"
  "srv/ResetScene.srv"
  "srv/CalibrateOutline.srv"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs sensor_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
