# The facetlab CLI: one thin command per subcommand over the libraries, the batch driver,
# the plots and the HTML report. OpenCV draws and writes the PNGs.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

add_library(facetlab_cli STATIC
  batch_command.cc
  calibrate_command.cc
  cli.cc
  command_options.cc
  command_provenance.cc
  compare_command.cc
  detect_command.cc
  facet_table.cc
  detection_options.cc
  file_names.cc
  fit_options.cc
  fit_summary.cc
  manifest_csv.cc
  plot_drawing.cc
  polar_plot.cc
  reconstruct_command.cc
  reconstruct_job.cc
  render_command.cc
  report_background.cc
  report_format.cc
  report_html.cc
  report_plots.cc
  screen_plot.cc
  stone_command.cc
  stone_proportions.cc
  trace_command.cc)
target_include_directories(facetlab_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(facetlab_cli PUBLIC facetlab_forward facetlab_rig facetlab_render
                                          facetlab_vision facetlab_inverse facetlab_calib CLI11::CLI11
                                          ${OpenCV_LIBS})
target_include_directories(facetlab_cli SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(facetlab_cli PRIVATE FACETLAB_VERSION="${PROJECT_VERSION}")
facetlab_project_target(facetlab_cli)

add_executable(facetlab main.cc)
target_link_libraries(facetlab PRIVATE facetlab_cli)
facetlab_project_target(facetlab)
