# Calibration from board images: corner detection, intrinsics with their uncertainty and
# model choice, the screen and camera pose in the rig frame, and the split-half check.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco)
find_package(Ceres REQUIRED)
add_library(facetlab_calib STATIC
  board_detection.cc
  camera_bundle.cc
  calib_json.cc
  camera_io.cc
  intrinsics.cc
  screen_pose.cc
  split_check.cc)
target_include_directories(facetlab_calib PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(facetlab_calib SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(facetlab_calib PUBLIC facetlab_render facetlab_rig Ceres::ceres ${OpenCV_LIBS})
facetlab_project_target(facetlab_calib)
