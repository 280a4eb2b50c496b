#include "vision/detections_json.h"

#include <cmath>

#include "util/math.h"

namespace facetlab::vision {
namespace {

const char* method_name(CentroidMethod method) {
  switch (method) {
    case CentroidMethod::kMoments:
      return "moments";
    case CentroidMethod::kGaussianFit:
      return "gaussian_fit_unsaturated";
    case CentroidMethod::kBlendFit:
      return "blend_fit";
    case CentroidMethod::kSaturatedMoments:
      return "moments_saturated";
  }
  return "moments";
}

nlohmann::json vector_json(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}

nlohmann::json trace_json(const Trace& t, const std::vector<Protrusion>& protrusions,
                          const rig::Rig& rig) {
  nlohmann::json out;
  out["id"] = t.id;
  out["pixel"] = {t.u, t.v};
  out["sigma_px"] = t.sigma_px;
  out["sigma_uv_px"] = {t.sigma_u_px, t.sigma_v_px};
  out["flux"] = t.flux;
  out["flux_sigma"] = t.flux_sigma;
  out["saturated"] = t.saturated;
  out["saturated_px"] = t.saturated_px;
  const Eigen::Vector2d pixel(t.u, t.v);
  const auto screen = rig::screen_point_from_pixel(rig, pixel);
  out["screen"] = screen ? vector_json(*screen) : nlohmann::json(nullptr);
  const auto direction = rig::direction_from_pixel(rig, pixel);
  out["direction"] =
      direction && direction->allFinite() ? vector_json(*direction) : nlohmann::json(nullptr);
  nlohmann::json list = nlohmann::json::array();
  for (const auto& p : protrusions) {
    list.push_back({{"angle_deg", p.angle_rad * 180.0 / kPi},
                    {"strength", p.strength},
                    {"snr", p.snr},
                    {"flux", p.flux}});
  }
  out["protrusions"] = list;
  out["area_px"] = t.area_px;
  out["moments"] = {{"uu", t.m_uu}, {"vv", t.m_vv}, {"uv", t.m_uv}};
  out["peak_snr"] = t.peak_snr;
  out["blended"] = t.blended;
  out["method"] = method_name(t.method);
  return out;
}

}  // namespace

nlohmann::json detections_to_json(const DetectionResult& result,
                                  const std::vector<std::vector<Protrusion>>& protrusions,
                                  const rig::Rig& rig) {
  nlohmann::json traces = nlohmann::json::array();
  for (std::size_t i = 0; i < result.traces.size(); ++i) {
    traces.push_back(trace_json(result.traces[i],
                                i < protrusions.size() ? protrusions[i] : std::vector<Protrusion>{},
                                rig));
  }
  nlohmann::json out;
  out["format"] = kDetectionsFormat;
  out["image_size"] = {result.residual.cols, result.residual.rows};
  out["traces"] = traces;
  out["background"] = {{"median_level", result.background.median_level},
                       {"median_noise", result.background.median_noise},
                       {"gain_e_per_dn", result.gain_e_per_dn},
                       {"saturation_level", result.saturation_level},
                       {"saturated_fraction", result.saturated_fraction}};
  return out;
}

}  // namespace facetlab::vision
