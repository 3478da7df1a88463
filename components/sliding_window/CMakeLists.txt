# Sliding window: the temporally local TSDF + ESDF of the recent scans, and submap cutting.
add_library(glocal_sliding_window src/sliding_window.cc)
target_include_directories(glocal_sliding_window PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glocal_sliding_window PUBLIC glocal_voxel glocal_common)
glocal_target_options(glocal_sliding_window)

add_subdirectory(node)
