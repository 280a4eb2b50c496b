include(GoogleTest)

# One test binary per library folder; each *_test.cc in the folder joins it, with the
# folder's other .cc files (references the tests share, e.g. forward/exact_polygons.cc).
function(facetlab_test_binary folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cc)
  if(NOT sources)
    return()
  endif()
  add_executable(facetlab_${folder}_tests ${sources})
  target_link_libraries(facetlab_${folder}_tests PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_compile_definitions(facetlab_${folder}_tests PRIVATE
    FACETLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FACETLAB_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
    FACETLAB_CLI="$<TARGET_FILE:facetlab>")
  facetlab_project_target(facetlab_${folder}_tests)
  # The tests' own code is compiled at -O1 in every build type (the libraries they test keep
  # theirs, -O3 in Release): their loops are small next to the libraries', and at -O3 they
  # compiled 25-30 % longer, in the largest share of scripts/test's time.
  target_compile_options(facetlab_${folder}_tests PRIVATE -O1)
  gtest_discover_tests(facetlab_${folder}_tests DISCOVERY_TIMEOUT 60
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

facetlab_test_binary(forward facetlab_forward)
facetlab_test_binary(calib facetlab_calib)
facetlab_test_binary(vision facetlab_vision)
facetlab_test_binary(inverse facetlab_inverse)
facetlab_test_binary(tools facetlab_cli)
if(TARGET facetlab_tools_tests)
  add_dependencies(facetlab_tools_tests facetlab)
endif()
