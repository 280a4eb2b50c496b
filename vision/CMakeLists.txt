# Trace and protrusion detection in screen photographs (OpenCV).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(facetlab_vision STATIC
  background.cc
  component_split.cc
  deblend.cc
  detect_photo.cc
  detections_json.cc
  gaussian_fit.cc
  overlay.cc
  png_structure.cc
  protrusions.cc
  segmentation.cc
  spot_moments.cc
  trace_detector.cc
  trace_measurement.cc)
target_include_directories(facetlab_vision PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(facetlab_vision SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(facetlab_vision PUBLIC facetlab_rig facetlab_forward ${OpenCV_LIBS})
facetlab_project_target(facetlab_vision)
