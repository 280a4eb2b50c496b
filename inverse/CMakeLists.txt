# Prediction, correspondence, the Ceres fit and its covariance, and the cut models.
# dlib is used header-only (its Hungarian solver), so it needs no link.
find_package(Ceres REQUIRED)
add_library(facetlab_inverse STATIC
  chi_square.cc
  correspondence.cc
  cut_fit.cc
  cut_model.cc
  displacement_model.cc
  distance_slopes.cc
  facet_search.cc
  facet_tiers.cc
  fit_consistency.cc
  fit_covariance.cc
  fit_json.cc
  fit_parameters.cc
  fit_problem.cc
  fit_results.cc
  fit_rounds.cc
  fit_status.cc
  flux_agreement.cc
  gated_assignment.cc
  gauge.cc
  held_parameters.cc
  laser_tilt.cc
  match_costs.cc
  pixel_grid.cc
  prediction.cc
  reconstruct.cc
  result_assembly.cc
  round_matching.cc
  stone_comparison.cc
  vote_support.cc)
target_include_directories(facetlab_inverse PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(facetlab_inverse PUBLIC facetlab_rig facetlab_forward Ceres::ceres)
facetlab_project_target(facetlab_inverse)
