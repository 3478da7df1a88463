# The wire types of the whole graph (DESIGN.md §2). Generated code stays in the build tree.
set(idl_root ${CMAKE_CURRENT_SOURCE_DIR})

# ROS 2 wire-compatible messages (same structure and DDS names as the public ROS 2 .msg
# definitions), for the topics ROS 2 tools read.
glocal_idl_library(glocal_ros_msgs OUTPUT_SUBDIR ros IDL_ROOT ${idl_root} FILES
  ${idl_root}/ros/builtin_interfaces.idl
  ${idl_root}/ros/std_msgs.idl
  ${idl_root}/ros/geometry_msgs.idl
  ${idl_root}/ros/nav_msgs.idl
  ${idl_root}/ros/sensor_msgs.idl)

glocal_idl_library(glocal_msgs OUTPUT_SUBDIR glocal_msgs IDL_ROOT ${idl_root} FILES
  ${idl_root}/glocal_msgs/common.idl
  ${idl_root}/glocal_msgs/sim.idl
  ${idl_root}/glocal_msgs/sensing.idl
  ${idl_root}/glocal_msgs/mapping.idl
  ${idl_root}/glocal_msgs/submaps.idl
  ${idl_root}/glocal_msgs/frontiers.idl
  ${idl_root}/glocal_msgs/planning.idl
  ${idl_root}/glocal_msgs/evaluation.idl)
