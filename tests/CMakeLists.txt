include(GoogleTest)
# OpenCV's own calibration functions are the independent references of the rig and board tests.
find_package(OpenCV REQUIRED COMPONENTS core calib3d imgproc aruco)

# One test binary per library folder. Tests in a suite whose name ends in ReleaseOnly get
# the ctest label release_only: they repeat, at many times the cost under the sanitizers,
# paths that smaller tests sanitize too (whole fits of several photos, renders compared
# with predictions), so scripts/test runs them in the Release pass only.
#   facetlab_test_binary(FOLDER SOURCES ... LINK ...)
function(facetlab_test_binary folder)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "SOURCES;LINK")
  set(target facetlab_${folder}_tests)
  list(TRANSFORM arg_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/)
  add_executable(${target} ${arg_SOURCES})
  target_link_libraries(${target} PRIVATE ${arg_LINK} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${target} PRIVATE FACETLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               FACETLAB_CLI="$<TARGET_FILE:facetlab>")
  facetlab_project_target(${target})
  # The tests' own code is compiled at -O1 in every build type (the libraries they test keep
  # theirs, -O3 in Release): their loops are small next to the libraries', and at -O3 they
  # compile 25-30 % longer.
  target_compile_options(${target} PRIVATE -O1)
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 TEST_FILTER "-*ReleaseOnly.*"
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 TEST_FILTER "*ReleaseOnly.*"
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                       PROPERTIES LABELS release_only)
endfunction()

facetlab_test_binary(util LINK facetlab_util SOURCES
  provenance_test.cc
  sha256_test.cc)
facetlab_test_binary(forward LINK facetlab_forward SOURCES
  absorption_test.cc
  beam_split_random_test.cc
  beam_split_test.cc
  beam_tree_test.cc
  cut_test_support.cc
  cuts_brilliant_test.cc
  cuts_catalogue_test.cc
  cuts_flat_test.cc
  cuts_step_test.cc
  cuts_symmetry_test.cc
  cuts_template_test.cc
  edge_rays_test.cc
  exact_polygons.cc
  gemcad_asc_test.cc
  gemcad_asc_writer_test.cc
  material_test.cc
  mesh_export_test.cc
  fresnel_test.cc
  mueller_test.cc
  optics_jet_test.cc
  optics_worked_example_test.cc
  polygon2_test.cc
  proportions_test.cc
  protrusions_test.cc
  ray_plane_test.cc
  scene_json_test.cc
  screen_geometry_test.cc
  snell_test.cc
  stone_geometry_cgal_test.cc
  stone_geometry_test.cc
  stone_json_test.cc
  stokes_frame_test.cc
  svg_drawing_test.cc
  trace_json_test.cc
  tracer_test.cc)
facetlab_test_binary(rig LINK facetlab_rig opencv_calib3d SOURCES
  camera_model_test.cc
  protrusion_angles_test.cc
  rig_json_test.cc
  rig_maps_test.cc)
facetlab_test_binary(render LINK facetlab_render opencv_calib3d SOURCES
  beam_profile_test.cc
  board_renderer_test.cc
  photo_classes_test.cc
  photo_renderer_test.cc)
facetlab_test_binary(vision LINK facetlab_vision facetlab_render SOURCES
  background_test.cc
  component_split_test.cc
  deblend_test.cc
  detect_photo_test.cc
  gaussian_fit_test.cc
  photo_classes_test.cc
  png_structure_test.cc
  protrusions_test.cc
  rendered_photo_test.cc
  segmentation_test.cc
  spot_moments_test.cc
  trace_detector_test.cc)
facetlab_test_binary(inverse LINK facetlab_inverse facetlab_render SOURCES
  beam_path_test.cc
  chi_square_test.cc
  correspondence_test.cc
  cut_model_test.cc
  displacement_model_test.cc
  distance_slopes_test.cc
  facet_search_test.cc
  facet_tiers_test.cc
  fit_json_test.cc
  fit_status_test.cc
  flux_agreement_test.cc
  gated_assignment_test.cc
  held_parameters_test.cc
  laser_tilt_test.cc
  match_costs_test.cc
  pixel_grid_test.cc
  protrusion_prediction_test.cc
  reconstruct_test.cc
  stone_comparison_test.cc
  vote_support_test.cc)
facetlab_test_binary(tools LINK facetlab_cli SOURCES
  batch_cli_test.cc
  cli_conventions_test.cc
  cli_test.cc
  file_names_test.cc
  fit_summary_test.cc
  manifest_csv_test.cc
  numeric_options_test.cc
  polar_plot_test.cc
  provenance_cli_test.cc
  reconstruct_command_test.cc
  render_command_test.cc
  report_browser_test.cc
  report_html_test.cc
  report_layers_test.cc
  stone_show_test.cc
  trace_command_test.cc)
# The CLI tests run the binary itself.
add_dependencies(facetlab_tools_tests facetlab)
facetlab_test_binary(calib LINK facetlab_calib facetlab_render SOURCES
  calibrate_cli_test.cc
  charuco_layout_test.cc
  camera_io_test.cc
  intrinsics_test.cc
  screen_pose_test.cc
  split_check_test.cc)
target_include_directories(facetlab_calib_tests PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(facetlab_calib_tests facetlab)
