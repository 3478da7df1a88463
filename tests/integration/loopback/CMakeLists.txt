# Loopback-only check of a running graph (3 participants, 2 processes): sockets and multicast
# memberships from /proc. socket_audit.h is also used by ros_interop (the Cyclone reader).
add_executable(integration_loopback loopback_test.cc)
target_link_libraries(integration_loopback PRIVATE glocal_transport GTest::gtest)
glocal_target_options(integration_loopback)

add_test(NAME integration.loopback.sockets_and_multicast COMMAND integration_loopback)
set_tests_properties(integration.loopback.sockets_and_multicast PROPERTIES
  ENVIRONMENT "GLOCAL_DDS_DOMAIN=122" TIMEOUT 240 LABELS "integration")
