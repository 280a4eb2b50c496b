# Project-wide helpers: errors, atomic file writes, JSON access with located errors,
# markup escaping, small math, union-find, SHA-256 and provenance. No dependency on the
# other folders.
add_library(facetlab_util STATIC
  atomic_file.cc
  json_access.cc
  markup_text.cc
  provenance.cc
  sha256.cc)
target_include_directories(facetlab_util PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(facetlab_util PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
facetlab_project_target(facetlab_util)

# The commit provenance records, read once when CMake configures (re-run cmake after a
# commit to refresh it); only provenance.cc sees it, so a new hash recompiles one file.
execute_process(COMMAND git rev-parse HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE facetlab_git_commit OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET RESULT_VARIABLE facetlab_git_result)
if(NOT facetlab_git_result EQUAL 0 OR facetlab_git_commit STREQUAL "")
  set(facetlab_git_commit "unknown")
endif()
set_source_files_properties(provenance.cc PROPERTIES COMPILE_DEFINITIONS
  "FACETLAB_VERSION=\"${PROJECT_VERSION}\";FACETLAB_GIT_COMMIT=\"${facetlab_git_commit}\"")
