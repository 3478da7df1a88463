include(GoogleTest)

# Adds a test folder once it has a CMakeLists.txt (folders land one by one).
function(glocal_test_subdirectory dir)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endfunction()

# One ctest entry per gtest case, on its own DDS domain (for executables that start processes).
function(glocal_gtest_case executable name filter domain timeout)
  add_test(NAME ${name} COMMAND ${executable} --gtest_filter=${filter})
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "GLOCAL_DDS_DOMAIN=${domain}" TIMEOUT ${timeout} LABELS "integration")
endfunction()

glocal_test_subdirectory(unit)
glocal_test_subdirectory(integration)
glocal_test_subdirectory(system)
glocal_test_subdirectory(bench)
