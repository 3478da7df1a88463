# Transport integration tests over loopback DDS, each on its own DDS domain.
add_executable(integration_zero_copy zero_copy_test.cc)
target_link_libraries(integration_zero_copy PRIVATE glocal_transport GTest::gtest_main)
glocal_target_options(integration_zero_copy)
gtest_discover_tests(integration_zero_copy
  PROPERTIES ENVIRONMENT "GLOCAL_DDS_DOMAIN=157" TIMEOUT 120 LABELS "integration")
