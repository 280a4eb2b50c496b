#include "vision/detect_photo.h"

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "forward/screen_geometry.h"
#include "util/error.h"
#include "util/math.h"
#include "vision/png_structure.h"

namespace facetlab::vision {
namespace {

std::string size_text(int w, int h) {
  return std::to_string(w) + " x " + std::to_string(h);
}

cv::Mat decode_mask(const DetectPhotoRequest& request, cv::Size size) {
  if (request.mask_bytes.empty()) return {};
  const cv::Mat mask = decode_image(request.mask_bytes, request.mask_name);
  if (mask.size() != size) {
    throw InputError(located(request.mask_name, "",
                             "mask is " + size_text(mask.cols, mask.rows) + " px, the photo " +
                                 size_text(size.width, size.height)));
  }
  cv::Mat gray = mask;
  if (mask.channels() > 1) {
    std::vector<cv::Mat> planes;
    cv::split(mask, planes);
    gray = planes[0];
    for (std::size_t i = 1; i < planes.size() && i < 3; ++i) gray = cv::max(gray, planes[i]);
  }
  // The file's convention (black = ignored, as render --mask: black = occluded) turned into
  // DetectOptions::mask's (non-zero = ignored).
  cv::Mat out;
  cv::compare(gray, 0, out, cv::CMP_EQ);
  return out;
}

// A blank photo (every pixel the same code, black included) has nothing to detect.
void reject_blank(const cv::Mat& image, const std::string& name) {
  double low = 0, high = 0;
  cv::minMaxLoc(image.reshape(1), &low, &high);
  if (low == high) {
    throw InputError(located(name, "",
                             high == 0 ? "the image is all black (is the lens cap on?)"
                                       : "the image is flat: every pixel has code " +
                                             std::to_string(static_cast<long>(high))));
  }
}

}  // namespace

cv::Mat decode_image(const std::string& bytes, const std::string& name) {
  if (is_png(bytes)) check_png_structure(bytes, name);
  const std::vector<uchar> buffer(bytes.begin(), bytes.end());
  cv::Mat image;
  if (!buffer.empty()) image = cv::imdecode(buffer, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  if (image.empty()) {
    throw InputError(located(name, "", "not an image OpenCV can read (PNG, TIFF, JPEG, ...)"));
  }
  if (image.depth() != CV_8U && image.depth() != CV_16U) {
    throw InputError(located(name, "", "only 8- and 16-bit images are supported"));
  }
  return image;
}

std::optional<PixelCircle> hole_in_pixels(const rig::Rig& rig) {
  const double radius_mm = rig.screen.hole_radius_mm;
  if (!(radius_mm > 0)) return std::nullopt;
  const auto centre = forward::screen_hole_center_in_rig(rig.screen);
  if (!centre) return std::nullopt;
  // The surface normal at the hole: the plane's, or the sphere's radial direction.
  const Eigen::Vector3d normal =
      rig.screen.kind == forward::Screen::Kind::kSphere
          ? Eigen::Vector3d((*centre - rig.screen.center_in_rig).normalized())
          : rig.screen.normal_in_rig.normalized();
  const Eigen::Vector3d e1 = normal.unitOrthogonal();
  const Eigen::Vector3d e2 = normal.cross(e1);
  const auto centre_px = rig::pixel_from_screen_point(rig, *centre);
  if (!centre_px) return std::nullopt;
  double radius_px = 0;
  for (int k = 0; k < 36; ++k) {
    const double a = 2 * kPi * k / 36;
    const auto rim = rig::pixel_from_screen_point(
        rig, Eigen::Vector3d(*centre + radius_mm * (std::cos(a) * e1 + std::sin(a) * e2)));
    if (!rim) return std::nullopt;
    radius_px = std::max(radius_px, (*rim - *centre_px).norm());
  }
  // One pixel more: the hole's rim glints.
  return PixelCircle{centre_px->x(), centre_px->y(), radius_px + 1.0};
}

DetectPhotoResult detect_photo(const DetectPhotoRequest& request, const rig::Rig& rig) {
  const cv::Mat image = decode_image(request.photo_bytes, request.photo_name);
  if (image.cols != rig.camera.width_px || image.rows != rig.camera.height_px) {
    throw InputError(located(request.photo_name, "",
                             "image is " + size_text(image.cols, image.rows) +
                                 " px but the rig's camera image_size is " +
                                 size_text(rig.camera.width_px, rig.camera.height_px)));
  }
  reject_blank(image, request.photo_name);
  LinearImage linear = linearise(image, request.linearisation, request.photo_name);
  DetectOptions options = request.detect;
  options.mask = decode_mask(request, image.size());
  if (!options.hole) options.hole = hole_in_pixels(rig);

  DetectPhotoResult out;
  out.detections = detect_traces(std::move(linear), options);
  if (!out.detections.refusal.empty()) {
    throw InputError(located(request.photo_name, "", out.detections.refusal));
  }
  out.protrusions = find_protrusions(out.detections, out.detections.saturated, request.protrusions);
  if (out.detections.traces.empty()) {
    out.warnings.push_back(
        located(request.photo_name, "",
                "no traces found above SNR " + std::to_string(options.min_snr).substr(0, 4)));
  }
  out.json = detections_to_json(out.detections, out.protrusions, rig);
  return out;
}

}  // namespace facetlab::vision
