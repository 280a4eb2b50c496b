# The stone, its optics and the beam tracer: everything the simulation needs, and nothing
# of cameras, photos or fitting.
add_library(facetlab_forward STATIC
  absorption.cc
  beam_split.cc
  cuts.cc
  cuts/cut_info.cc
  cuts/cut_values.cc
  cuts/facet_labels.cc
  cuts/flat.cc
  cuts/prism.cc
  cuts/round_brilliant.cc
  cuts/step_cut.cc
  gear_tiers.cc
  edge_rays.cc
  gemcad_asc.cc
  gemcad_asc_writer.cc
  material.cc
  mesh_export.cc
  narrow_facets.cc
  polygon2.cc
  proportions.cc
  protrusions.cc
  scene_json.cc
  stone.cc
  stone_file.cc
  stone_geometry.cc
  stone_json.cc
  stone_summary.cc
  svg_drawing.cc
  trace_json.cc
  tracer.cc)
target_include_directories(facetlab_forward PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(facetlab_forward PUBLIC facetlab_util Eigen3::Eigen nlohmann_json::nlohmann_json
                                       PRIVATE CGAL::CGAL)
facetlab_project_target(facetlab_forward)
