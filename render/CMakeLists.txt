# Synthetic photographs of the experiment (traces through the lens, sensor noise) and of
# calibration boards, each with its truth.
find_package(OpenCV REQUIRED COMPONENTS core imgproc aruco)
add_library(facetlab_render STATIC
  beam_profile.cc
  board_renderer.cc
  energy_buffer.cc
  photo_renderer.cc
  render_truth.cc
  sensor_model.cc
  trace_cells.cc)
target_include_directories(facetlab_render PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(facetlab_render SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(facetlab_render PUBLIC facetlab_rig facetlab_forward ${OpenCV_LIBS})
facetlab_project_target(facetlab_render)
