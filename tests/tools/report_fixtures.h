#pragma once

// A fit result with two photos and the text checks shared by the report and fit-summary tests.

#include <cctype>
#include <cstddef>
#include <string>

#include "inverse/reconstruct.h"

namespace facetlab::inverse::testing {

inline size_t count_of(const std::string& text, const std::string& part) {
  size_t count = 0;
  for (size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++count;
  return count;
}

// "nan", "inf", "infinity" as words, in any case: what printf makes of non-finite numbers.
// (A hand scan rather than std::regex, which trips GCC's -Wmaybe-uninitialized under ASan.)
inline bool has_non_finite_text(const std::string& text) {
  std::string lower = text;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const auto is_word = [&](size_t at) {
    return at < lower.size() && std::isalnum(static_cast<unsigned char>(lower[at]));
  };
  for (const char* word_text : {"nan", "inf", "infinity"}) {
    const std::string word = word_text;
    for (size_t at = lower.find(word); at != std::string::npos; at = lower.find(word, at + 1)) {
      if ((at == 0 || !is_word(at - 1)) && !is_word(at + word.size())) return true;
    }
  }
  return false;
}

inline ReconstructResult two_photo_result() {
  ReconstructResult result;
  result.rms_cad_px = 2.5;
  result.rms_px = 0.123456;
  result.matched = 3;
  result.unmatched_predicted = 2;
  result.unmatched_detected = 1;
  result.rounds = 4;
  result.solver_iterations = 37;
  result.time_s = 1.234;
  PhotoTraces first;
  first.image_width_px = 2000;
  first.image_height_px = 1500;
  first.detected_px = {{100, 200}, {1500, 700}, {40, 1400}};
  first.predicted_cad_px = {{104, 203}, {1490, 690}};
  first.predicted_fitted_px = {{100.5, 199.75}, {1500.25, 700.0}};
  PhotoTraces second = first;
  result.photos = {first, second};
  result.residuals = {{0, {100, 200}, {100.5, 199.75}, "table pavilion_1 table", "TRT", {}, {}},
                      {0, {1500, 700}, {1500.25, 700.0}, "crown_2", "R", {}, {}},
                      {1, {40, 1400}, {40.0, 1400.125}, "crown_3", "R", {}, {}}};
  // Beyond 3 sigma: crown_1's normal (10 sigma), <script>'s normal (59 sigma) and table's
  // distance (5 sigma); the other three cells are within. Every facet on enough traces
  // (table exactly kFewTraces).
  result.deviations = {{"crown_1", 0.1, 0.01, 0.001, 0.001, 12},
                       {"<script>alert(1)</script>", 0.0123456, 0.00021, -0.002, 0.001, 5},
                       {"table", 0.002, 0.004, 0.05, 0.01, kFewTraces}};
  result.parameters = {{"crown_1.polar_deg", 0.1, 0.0123, 1.0, true},
                       {"crown_1.distance_mm", 2.1, 0.049, 0.05, false},
                       {"a\"b&c", 0.0, 0.5, 1.0, true}};
  result.log = {"round 1: 3 matched, rms 0.5 px", "round 2: gate <5 px> & done"};
  return result;
}

}  // namespace facetlab::inverse::testing
