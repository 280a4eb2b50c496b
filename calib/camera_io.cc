#include "calib/camera_io.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "rig/rig_json.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace facetlab::calib {
namespace {

bool ends_with(const std::string& text, const std::string& tail) {
  return text.size() >= tail.size() &&
         text.compare(text.size() - tail.size(), tail.size(), tail) == 0;
}

int positive_int(const cv::FileStorage& storage, const char* key, const std::string& file) {
  const cv::FileNode node = storage[key];
  if (node.empty() || !node.isInt() || static_cast<int>(node) <= 0) {
    throw InputError(located(file, key, "must be a positive whole number"));
  }
  return static_cast<int>(node);
}

}  // namespace

rig::Camera camera_from_opencv_yaml(const std::string& text, const std::string& file) {
  cv::FileStorage storage;
  try {
    storage.open(text,
                 cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception&) {
    throw InputError(located(file, "", "not OpenCV FileStorage YAML"));
  }
  if (!storage.isOpened()) throw InputError(located(file, "", "not OpenCV FileStorage YAML"));
  rig::Camera camera;
  camera.width_px = positive_int(storage, "image_width", file);
  camera.height_px = positive_int(storage, "image_height", file);
  cv::Mat k, distortion;
  try {
    storage["camera_matrix"] >> k;
    storage["distortion_coefficients"] >> distortion;
  } catch (const cv::Exception&) {
    throw InputError(located(file, "", "camera_matrix or distortion_coefficients is not a matrix"));
  }
  if (k.rows != 3 || k.cols != 3)
    throw InputError(located(file, "camera_matrix", "must be a 3x3 matrix"));
  if (!distortion.empty() && distortion.rows != 1 && distortion.cols != 1) {
    throw InputError(located(file, "distortion_coefficients", "must be a 1xN or Nx1 matrix"));
  }
  k.convertTo(k, CV_64F);
  if (!distortion.empty()) distortion.convertTo(distortion, CV_64F);
  for (int i = 0; i < static_cast<int>(distortion.total()); ++i) {
    camera.distortion.push_back(distortion.at<double>(i));
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) camera.k_matrix(i, j) = k.at<double>(i, j);
  }
  // The rig format's own validation (finite, K upper triangular, fx, fy > 0, coefficient
  // count) applies through a round trip of the camera-only document.
  return rig::camera_from_rig_json(rig::camera_only_rig_json(camera), file);
}

rig::Camera read_camera_any(const std::string& path) {
  if (ends_with(path, ".yaml") || ends_with(path, ".yml")) {
    return camera_from_opencv_yaml(read_text_file(path), path);
  }
  return rig::read_camera_file(path);
}

}  // namespace facetlab::calib
