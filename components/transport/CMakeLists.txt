# The only component that includes Fast DDS: participant on the loopback-only profile, typed
# RAII endpoints with bounded queues, zero-copy loans, the lockstep barrier, shutdown.
add_library(glocal_transport
  src/participant.cc
  src/endpoint.cc
  src/convert.cc
  src/report.cc
  src/lockstep.cc
  src/shutdown.cc
  src/submap_poses.cc)
target_include_directories(glocal_transport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glocal_transport PUBLIC glocal_common glocal_msgs glocal_ros_msgs fastrtps fastcdr nlohmann_json::nlohmann_json
                                              spdlog::spdlog Threads::Threads)
target_compile_definitions(glocal_transport PRIVATE GLOCAL_SOURCE_DIR="${GLOCAL_SOURCE_DIR}")
glocal_target_options(glocal_transport)
