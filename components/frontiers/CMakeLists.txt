# Frontier service core: per-submap frontier candidates and traversability skeletons, the global
# frontier set (and the paper's Merged and Submap comparison methods), global path search.
file(GLOB glocal_frontiers_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(glocal_frontiers ${glocal_frontiers_sources})
target_include_directories(glocal_frontiers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glocal_frontiers PUBLIC glocal_voxel glocal_common Eigen3::Eigen
  nlohmann_json::nlohmann_json)
glocal_target_options(glocal_frontiers)

add_subdirectory(node)
