# The frontier service's DDS adapter: finished submaps, submap poses and the window in; the
# versioned frontier set out.
add_library(glocal_frontiers_node src/frontiers_node.cc)
target_include_directories(glocal_frontiers_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glocal_frontiers_node PUBLIC glocal_frontiers glocal_submaps glocal_voxel_wire
  glocal_transport)
glocal_target_options(glocal_frontiers_node)
