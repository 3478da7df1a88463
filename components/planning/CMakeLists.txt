# Planning core (no DDS): the planner stand-in `route` and the exploration planner (map queries,
# the local planner's viewpoint graph and gains, global path execution, the state machine).
file(GLOB glocal_planning_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(glocal_planning ${glocal_planning_sources})
target_include_directories(glocal_planning PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glocal_planning PUBLIC glocal_common glocal_voxel glocal_sensing
  Eigen3::Eigen)
glocal_target_options(glocal_planning)

add_subdirectory(node)
