# The global map's DDS adapter: submaps and loop closures in, submap poses and the local area out.
add_library(glocal_submaps_node src/submaps_node.cc)
target_include_directories(glocal_submaps_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glocal_submaps_node PUBLIC glocal_submaps glocal_voxel_wire glocal_transport)
glocal_target_options(glocal_submaps_node)
