#include "calib/camera_io.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "calib_fixtures.h"
#include "rig/rig_json.h"
#include "util/error.h"

namespace facetlab::calib {
namespace {

TEST(CameraIo, OpenCvYamlReadsBackTheCameraExactly) {
  rig::Camera camera = testing::rational_camera();
  const std::string yaml = rig::intrinsics_to_opencv_yaml(camera);
  const rig::Camera back = camera_from_opencv_yaml(yaml, "cam.yaml");
  EXPECT_EQ(back.width_px, 640);
  EXPECT_EQ(back.height_px, 480);
  EXPECT_EQ(back.k_matrix, camera.k_matrix);
  EXPECT_EQ(back.distortion, camera.distortion);
}

TEST(CameraIo, ReadsWhatOpenCvsOwnWriterWrites) {
  // Written by cv::FileStorage itself, as OpenCV's calibration sample does.
  cv::FileStorage out(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  out << "image_width" << 800 << "image_height" << 600;
  out << "camera_matrix" << (cv::Mat_<double>(3, 3) << 700, 0, 399.5, 0, 701, 299.5, 0, 0, 1);
  out << "distortion_coefficients" << (cv::Mat_<double>(5, 1) << -0.1, 0.02, 0.001, 0.0, 0.003);
  const rig::Camera camera = camera_from_opencv_yaml(out.releaseAndGetString(), "cam.yml");
  EXPECT_EQ(camera.k_matrix(1, 1), 701);
  EXPECT_EQ(camera.k_matrix(0, 2), 399.5);
  EXPECT_EQ(camera.distortion, (std::vector<double>{-0.1, 0.02, 0.001, 0.0, 0.003}));
}

TEST(CameraIo, MissingKeysAndBadValuesAreErrors) {
  const std::string no_size =
      "%YAML:1.0\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
      "   data: [ 700., 0., 399.5, 0., 700., 299.5, 0., 0., 1. ]\n";
  try {
    camera_from_opencv_yaml(no_size, "cam.yaml");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "cam.yaml: image_width: must be a positive whole number");
  }
  try {
    camera_from_opencv_yaml("%YAML:1.0\nimage_width: 8\nimage_height: 6\n", "cam.yaml");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "cam.yaml: camera_matrix: must be a 3x3 matrix");
  }
  rig::Camera negative = testing::small_camera();
  negative.k_matrix(0, 0) = -5;
  try {
    camera_from_opencv_yaml(rig::intrinsics_to_opencv_yaml(negative), "cam.yaml");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("cam.yaml: /camera/K/0/0", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace facetlab::calib
