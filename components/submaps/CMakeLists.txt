# Global map: submap collection, 4-DoF pose graph (Ceres), loop-closure refinement (PCL GICP),
# spatial index, local area, persistence.
find_package(Ceres 2.1 REQUIRED)
find_package(MPI COMPONENTS C)  # PCL's io needs MPI's C target first (fastdds_notes.md §9)
find_package(PCL 1.13 REQUIRED COMPONENTS common registration)
find_package(ZLIB REQUIRED)  # crc32 of the persisted files

file(GLOB glocal_submaps_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(glocal_submaps ${glocal_submaps_sources})
target_include_directories(glocal_submaps PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glocal_submaps PUBLIC glocal_voxel glocal_common Eigen3::Eigen
  PRIVATE Ceres::ceres ZLIB::ZLIB ${PCL_LIBRARIES})
target_include_directories(glocal_submaps SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
glocal_target_options(glocal_submaps)

add_subdirectory(node)
