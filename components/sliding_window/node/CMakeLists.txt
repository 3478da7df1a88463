# The sliding window's DDS adapter, and the block-batch wire format with the mirror that
# consumers (planning, submaps) keep of a published map.
add_library(glocal_sliding_window_node src/block_wire.cc src/map_mirror.cc
  src/sliding_window_node.cc)
target_include_directories(glocal_sliding_window_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glocal_sliding_window_node PUBLIC glocal_sliding_window glocal_transport)
glocal_target_options(glocal_sliding_window_node)
