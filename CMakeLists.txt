cmake_minimum_required(VERSION 3.25)
project(glocal VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(GLOCAL_WERROR "Treat warnings as errors (on in CI)" OFF)
set(GLOCAL_SANITIZE "" CACHE STRING "Sanitizers: address,undefined | thread | empty")
option(GLOCAL_BUILD_TESTS "Build tests and benchmarks" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GlocalTarget)
include(GlocalIdl)

find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

# Where apps find config/ at run time when started from the build tree.
set(GLOCAL_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(idl)
add_subdirectory(components)
add_subdirectory(apps)

if(GLOCAL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  add_subdirectory(tests)
endif()

# Installed layout (used by the runtime image): executables in bin/, config in share/glocal/.
install(DIRECTORY config/ DESTINATION share/glocal/config)
