# facetlab_project_target(TARGET): the settings every target of ours carries: C++17, the
# warnings (as errors with FACETLAB_WERROR) for our own code, the optional unity build and
# the optional sanitizers. Third-party headers are included as SYSTEM by their imported
# targets, so their warnings stay out.
function(facetlab_project_target target)
  target_compile_features(${target} PUBLIC cxx_std_17)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
                                            $<$<BOOL:${FACETLAB_WERROR}>:-Werror>)
  if(FACETLAB_UNITY_BUILD)
    # Six sources per compiler run: Eigen, JSON, GoogleTest and CGAL are parsed and
    # instantiated once per batch instead of once per file.
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)
  endif()
  if(FACETLAB_BUILD_FUZZERS)
    # Coverage instrumentation for libFuzzer in every target the fuzzers link.
    target_compile_options(${target} PUBLIC -fsanitize=fuzzer-no-link)
  endif()
  if(FACETLAB_SANITIZE)
    # GCC's flow analysis reports false "maybe uninitialized" values inside CGAL and Boost
    # once the sanitizers instrument the code.
    target_compile_options(${target} PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
    # vptr is off: CGAL's In_place_list (arrangements, used by the tests' exact references)
    # downcasts list nodes in a way the vptr check reports, in code that is not ours.
    target_compile_options(${target} PUBLIC -fsanitize=address,undefined -fno-sanitize=vptr
                                            -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    target_link_options(${target} PUBLIC -fsanitize=address,undefined)
  endif()
endfunction()
