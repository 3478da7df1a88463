# Simulator core: lidar, kinematic vehicle, odometry drift, place recognition.
add_library(glocal_sensing
  src/drift.cc
  src/lidar.cc
  src/place_recognition.cc
  src/simulator.cc
  src/vehicle.cc)
target_include_directories(glocal_sensing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glocal_sensing PUBLIC glocal_common glocal_world)
glocal_target_options(glocal_sensing)

add_subdirectory(node)
