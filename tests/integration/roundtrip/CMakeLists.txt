# Every wire type (idl/glocal/*.idl, idl/ros/*.idl) round trip between two processes over
# loopback DDS. The echo process is this executable started with --echo; one ctest runs every
# type against one echo process (the gtest output lists each type).
add_executable(integration_roundtrip roundtrip_test.cc)
target_link_libraries(integration_roundtrip PRIVATE glocal_transport GTest::gtest)
target_compile_definitions(integration_roundtrip PRIVATE GLOCAL_IDL_ROOT="${PROJECT_SOURCE_DIR}/idl")
glocal_target_options(integration_roundtrip)

add_test(NAME integration.roundtrip.every_wire_type COMMAND integration_roundtrip)
set_tests_properties(integration.roundtrip.every_wire_type PROPERTIES
  ENVIRONMENT "GLOCAL_DDS_DOMAIN=121" TIMEOUT 600 LABELS "integration")
