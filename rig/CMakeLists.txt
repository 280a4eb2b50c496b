# The rig: camera intrinsics and distortion (OpenCV conventions), camera pose, screen,
# laser, and the pixel <-> screen <-> direction maps.
find_package(OpenCV REQUIRED COMPONENTS core)
add_library(facetlab_rig STATIC
  camera_model.cc
  protrusion_angles.cc
  rig.cc
  rig_json.cc)
target_include_directories(facetlab_rig PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(facetlab_rig SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(facetlab_rig PUBLIC facetlab_forward ${OpenCV_LIBS})
facetlab_project_target(facetlab_rig)
