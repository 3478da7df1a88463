# Pure core: triangle meshes (assimp I/O, Embree queries), world config and seeded generators.
find_package(assimp REQUIRED)
find_package(embree 3 REQUIRED)

add_library(glocal_world
  src/generators.cc
  src/maze.cc
  src/mesh.cc
  src/mesh_index.cc
  src/room.cc
  src/tunnels.cc
  src/world.cc)
target_include_directories(glocal_world PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(glocal_world PUBLIC glocal_common Eigen3::Eigen PRIVATE assimp::assimp embree)
glocal_target_options(glocal_world)
