#include "tools/detection_options.h"

#include <CLI/CLI.hpp>
#include <algorithm>

#include "tools/command_options.h"
#include "util/atomic_file.h"

namespace facetlab::cli {

void add_detection_options(CLI::App* command, DetectionSettings* d) {
  command->add_option("--mask", d->mask_path,
                      "Mask image of the photo's size: black (0) pixels are ignored, others used "
                      "(the same convention as render --mask)");
  command
      ->add_option("--gamma", d->gamma, "Linearisation: linear = (code/full)^gamma; 2.2 for sRGB")
      ->capture_default_str()
      ->check(number_between(0.05, 20));
  command->add_option("--min-snr", d->min_snr, "Matched-filter SNR a trace must reach")
      ->capture_default_str()
      ->check(positive_number());
  command
      ->add_option("--gain", d->gain_e_per_dn,
                   "Electrons per linear DN for photon noise (default: from the background)")
      ->check(positive_number());
  command
      ->add_option("--saturation-code", d->saturation_code,
                   "Stored code at which the sensor clips (default: the top code)")
      ->check(number_above_up_to(0, 65535));
  command
      ->add_option("--black-level", d->black_level_dn,
                   "Linear DN of a black pixel, for the gain estimate from the background")
      ->capture_default_str()
      ->check(number_between(0, 65535));
}

vision::DetectPhotoRequest detection_request(const std::string& photo_path,
                                             const DetectionSettings& d) {
  vision::DetectPhotoRequest request;
  request.photo_bytes = read_text_file(photo_path);
  request.photo_name = photo_path;
  if (!d.mask_path.empty()) {
    request.mask_bytes = read_text_file(d.mask_path);
    request.mask_name = d.mask_path;
  }
  request.linearisation.gamma = d.gamma;
  request.linearisation.saturation_code = d.saturation_code;
  request.detect.min_snr = d.min_snr;
  request.detect.grow_snr = std::min(request.detect.grow_snr, 0.5 * d.min_snr);
  request.detect.gain_e_per_dn = d.gain_e_per_dn;
  request.detect.black_level_dn = d.black_level_dn;
  return request;
}

}  // namespace facetlab::cli
