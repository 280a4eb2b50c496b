# Project-wide helpers: errors, atomic file writes, JSON access with located errors,
# markup escaping, small math and union-find. No dependency on the other folders.
add_library(facetlab_util STATIC
  atomic_file.cc
  json_access.cc
  markup_text.cc)
target_include_directories(facetlab_util PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(facetlab_util PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
facetlab_project_target(facetlab_util)
