# Pure core shared by the mapping components: block-hashed TSDF/ESDF layers, the projective
# lidar integrator and its exact inverse, the ESDF, map queries, meshing and PCD export, and
# the spatial index of submaps.
# PCL's io component needs MPI's C target first (fastdds_notes.md §9).
find_package(MPI COMPONENTS C)
find_package(PCL 1.13 REQUIRED COMPONENTS common io)

add_library(glocal_voxel
  src/esdf.cc
  src/export.cc
  src/grid.cc
  src/mesh_extraction.cc
  src/projective_integrator.cc
  src/queries.cc
  src/spatial_index.cc
  src/voxels.cc)
target_include_directories(glocal_voxel PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glocal_voxel PUBLIC glocal_common glocal_world Eigen3::Eigen Threads::Threads
  PRIVATE ${PCL_LIBRARIES})
target_include_directories(glocal_voxel SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
glocal_target_options(glocal_voxel)

add_subdirectory(wire)
