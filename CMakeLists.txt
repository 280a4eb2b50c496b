cmake_minimum_required(VERSION 3.25)
project(facetlab VERSION 0.1.0 LANGUAGES CXX)

# Targets carry their own requirements; nothing here sets global compile flags.
option(FACETLAB_BUILD_TESTS "Build the GoogleTest suites" ON)
option(FACETLAB_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(FACETLAB_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
option(FACETLAB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# Off by default so that a newer compiler's new warnings do not stop a user's build;
# scripts/build (and so scripts/test and CI) turns it on.
option(FACETLAB_WERROR "Treat compiler warnings in facetlab's own code as errors" OFF)
# A unity build takes a third less compile CPU (docs/performance.md, "Build time"); scripts/build
# turns it on. The sanitizer build in scripts/test leaves it off, so every file still
# compiles on its own includes.
option(FACETLAB_UNITY_BUILD "Compile each target's sources in batches of six" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(cmake/facetlab_target.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CGAL REQUIRED)
find_package(CLI11 REQUIRED)

# In dependency order: each folder uses only those above it.
add_subdirectory(util)
add_subdirectory(forward)
add_subdirectory(rig)
add_subdirectory(render)
add_subdirectory(calib)
add_subdirectory(vision)
add_subdirectory(inverse)
add_subdirectory(tools)

if(FACETLAB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(FACETLAB_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(FACETLAB_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
