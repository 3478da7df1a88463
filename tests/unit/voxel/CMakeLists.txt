include(GoogleTest)

# export_test reads the PCD files back through PCL's own reader.
find_package(MPI COMPONENTS C)
find_package(PCL 1.13 REQUIRED COMPONENTS common io)

add_executable(unit_voxel
  esdf_test.cc
  export_test.cc
  grid_test.cc
  integrator_test.cc
  mesh_extraction_test.cc
  queries_test.cc)
target_link_libraries(unit_voxel PRIVATE glocal_voxel GTest::gtest_main ${PCL_LIBRARIES})
target_include_directories(unit_voxel SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
glocal_target_options(unit_voxel)
gtest_discover_tests(unit_voxel)
