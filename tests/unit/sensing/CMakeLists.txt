include(GoogleTest)

add_executable(unit_sensing
  drift_test.cc
  lidar_test.cc
  place_recognition_test.cc
  test_meshes.cc
  vehicle_test.cc)
target_link_libraries(unit_sensing PRIVATE glocal_sensing GTest::gtest_main)
glocal_target_options(unit_sensing)
gtest_discover_tests(unit_sensing)
