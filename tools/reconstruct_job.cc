#include "tools/reconstruct_job.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "forward/stone_file.h"
#include "inverse/cut_model.h"
#include "inverse/fit_json.h"
#include "rig/rig_json.h"
#include "tools/file_names.h"
#include "tools/fit_summary.h"
#include "tools/report_background.h"
#include "tools/report_html.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "util/json_access.h"
#include "util/math.h"
#include "vision/detect_photo.h"

namespace facetlab::cli {
namespace {

std::string default_title(const ReconstructJob& job) {
  std::string title = "facetlab reconstruct: " + job.stone + " from";
  for (const PhotoInput& p : job.photos) title += " " + p.path;
  return title;
}

// The photos behind the report's overlays; none for detections read from a file.
std::vector<std::string> report_backgrounds(const ReconstructJob& job) {
  std::vector<std::string> backgrounds;
  for (const PhotoInput& photo : job.photos) {
    const bool image = !ends_with_ignoring_case(photo.path, ".json");
    backgrounds.push_back(image ? report_background_uri(read_text_file(photo.path)) : "");
  }
  return backgrounds;
}

}  // namespace

std::vector<inverse::DetectedTrace> detect_in_photo(const std::string& path, const rig::Rig& rig,
                                                    const DetectionSettings& settings) {
  const vision::DetectPhotoResult detected =
      vision::detect_photo(detection_request(path, settings), rig);
  std::vector<inverse::DetectedTrace> traces;
  for (std::size_t i = 0; i < detected.detections.traces.size(); ++i) {
    const vision::Trace& t = detected.detections.traces[i];
    inverse::DetectedTrace trace;
    trace.pixel = Eigen::Vector2d(t.u, t.v);
    trace.sigma_px = t.sigma_px;
    trace.flux = t.flux;
    trace.saturated = t.saturated;
    for (const vision::Protrusion& p : detected.protrusions[i])
      trace.protrusion_angles_rad.push_back(p.angle_rad);
    traces.push_back(trace);
  }
  return traces;
}

std::vector<inverse::DetectedTrace> read_detections_file(const std::string& path) {
  const nlohmann::json document = parse_json_text(read_text_file(path), path);
  const JsonPlace root(path, document);
  const JsonPlace traces = root["traces"];
  traces.require_array();
  std::vector<inverse::DetectedTrace> out;
  for (std::size_t i = 0; i < traces.size(); ++i) {
    const JsonPlace t = traces[i];
    inverse::DetectedTrace trace;
    const std::vector<double> pixel = t["pixel"].numbers();
    if (pixel.size() != 2) t["pixel"].fail("must be [u, v]");
    trace.pixel = Eigen::Vector2d(pixel[0], pixel[1]);
    trace.sigma_px = t["sigma_px"].number();
    if (trace.sigma_px < 0) t["sigma_px"].fail("must be >= 0");
    trace.flux = t["flux"].number();
    trace.saturated = t["saturated"].boolean();
    if (t.has("protrusions")) {
      const JsonPlace protrusions = t["protrusions"];
      protrusions.require_array();
      for (std::size_t k = 0; k < protrusions.size(); ++k)
        trace.protrusion_angles_rad.push_back(protrusions[k]["angle_deg"].number() * kPi / 180.0);
    }
    out.push_back(trace);
  }
  return out;
}

ReconstructJobOutput run_reconstruct_job(const ReconstructJob& job) {
  if (job.photos.empty()) throw InputError("reconstruct: give at least one --photo");
  forward::AscOptions asc;
  asc.girdle_diameter_mm = job.girdle_diameter_mm;
  const forward::Stone cad = forward::read_stone_file(job.stone, asc);
  // A stone the cut model cannot fit is refused before the photos are read and detected.
  if (job.options.model == inverse::StoneModel::kCut ||
      job.options.model == inverse::StoneModel::kCutThenFacets)
    inverse::cut_model_of(cad, job.options);
  std::vector<inverse::PhotoObservation> observations;
  for (const PhotoInput& photo : job.photos) {
    inverse::PhotoObservation observation;
    observation.name = photo.path;
    observation.rig = rig::read_rig_file(photo.rig);
    observation.turn_deg = photo.turn_deg;
    observation.detected = ends_with_ignoring_case(photo.path, ".json")
                               ? read_detections_file(photo.path)
                               : detect_in_photo(photo.path, observation.rig, job.detection);
    if (job.options.progress)
      job.options.progress(photo.path + ": " + std::to_string(observation.detected.size()) +
                           " traces detected");
    observations.push_back(std::move(observation));
  }
  ReconstructJobOutput output;
  output.result = inverse::reconstruct(cad, observations, job.options);
  nlohmann::json fitted = inverse::fitted_stone_json(output.result, job.options);
  if (!job.provenance.is_null()) fitted["provenance"] = job.provenance;
  output.fitted_json = dump_json(fitted);
  output.report_html = inverse::reconstruct_report_html(
      output.result, job.report_title.empty() ? default_title(job) : job.report_title,
      report_backgrounds(job));
  output.summary = inverse::format_fit_summary(output.result);
  return output;
}

}  // namespace facetlab::cli
