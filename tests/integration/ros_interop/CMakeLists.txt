# ROS 2 interop: Cyclone DDS (an independent implementation, standing in for rmw_cyclonedds)
# reads glocal's ROS-compatible topics. Cyclone's idlc compiles the very same idl/ros/*.idl.
find_package(CycloneDDS QUIET)
if(NOT CycloneDDS_FOUND)
  message(STATUS "ros_interop: CycloneDDS not found (cyclonedds-dev, cyclonedds-tools); test skipped")
  return()
endif()

set(_idl_root ${PROJECT_SOURCE_DIR}/idl)
# BASE_DIR keeps the ros/ subfolder so the generated '#include "ros/std_msgs.h"' resolves;
# INCLUDES resolves the IDL's own '#include "ros/std_msgs.idl"'. case-sensitive: the
# PointField constants INT8/UINT8/... would otherwise collide with the IDL keywords int8/uint8.
idlc_generate(TARGET glocal_ros_interop_cyclone_types
  BASE_DIR ${_idl_root}
  INCLUDES ${_idl_root}
  FEATURES case-sensitive
  DEFAULT_EXTENSIBILITY final
  FILES
    ${_idl_root}/ros/builtin_interfaces.idl
    ${_idl_root}/ros/std_msgs.idl
    ${_idl_root}/ros/geometry_msgs.idl
    ${_idl_root}/ros/nav_msgs.idl
    ${_idl_root}/ros/sensor_msgs.idl)

add_executable(ros_interop_cyclone_reader cyclone_reader.c)
target_link_libraries(ros_interop_cyclone_reader PRIVATE glocal_ros_interop_cyclone_types CycloneDDS::ddsc m)
target_include_directories(ros_interop_cyclone_reader PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(ros_interop_cyclone_reader PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)

add_executable(integration_ros_interop ros_interop_test.cc)
target_link_libraries(integration_ros_interop PRIVATE glocal_transport GTest::gtest_main)
target_include_directories(integration_ros_interop PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(integration_ros_interop PRIVATE
  GLOCAL_CYCLONE_READER="$<TARGET_FILE:ros_interop_cyclone_reader>")
add_dependencies(integration_ros_interop ros_interop_cyclone_reader)
glocal_target_options(integration_ros_interop)

gtest_discover_tests(integration_ros_interop
  TEST_PREFIX "integration.ros_interop."
  DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "GLOCAL_DDS_DOMAIN=120" TIMEOUT 240 LABELS "integration")
