# ROS 2 package of the mvpd pose messages: copy this folder into a colcon workspace.
cmake_minimum_required(VERSION 3.8)
project(mvpd_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  msg/Joint.msg msg/Person.msg msg/PoseFrame.msg msg/Bone.msg msg/Skeleton.msg
  msg/CameraStatus.msg msg/PipelineStatus.msg)
ament_package()
