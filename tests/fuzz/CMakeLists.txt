# libFuzzer targets, one per reader. Built only with clang (FACETLAB_BUILD_FUZZERS=ON).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FACETLAB_BUILD_FUZZERS needs clang (CMAKE_CXX_COMPILER=clang++)")
endif()
set(facetlab_fuzzers
  gemcad_asc_fuzzer
  manifest_csv_fuzzer
  rig_json_fuzzer
  scene_json_fuzzer
  stone_json_fuzzer)
foreach(name ${facetlab_fuzzers})
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE facetlab_rig facetlab_forward)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  facetlab_project_target(${name})
endforeach()
# The manifest reader lives with the CLI but needs only forward/.
target_sources(manifest_csv_fuzzer PRIVATE ${PROJECT_SOURCE_DIR}/tools/manifest_csv.cc)
