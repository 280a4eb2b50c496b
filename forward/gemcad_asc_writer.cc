// GemCad text design writer (.asc), the inverse of parse_gemcad_asc.
//
// GemCad has no facet groups: a reader derives them from the angle (table, crown, girdle,
// pavilion, culet), so groups such as "star" or "upper_girdle" come back as "crown". Facet
// names survive (`n <name>`, blanks and control bytes replaced by '_'), except names the
// reader generates itself for an unnamed index, which are left out.

#include <cmath>
#include <cstdio>

#include "forward/gear_tiers.h"
#include "forward/gemcad_asc.h"
#include "forward/stone_summary.h"
#include "util/error.h"

namespace facetlab::forward {
namespace {

constexpr double kAngleResolutionDeg = 1e-6;  // "%.6f"
constexpr double kDistanceResolution = 1e-8;  // "%.8f", in units of the girdle radius
constexpr double kIndexResolution = 1e-6;     // of a tooth
constexpr const char* kLineEnd = "\r\n";      // what GemCad for Windows writes

std::string printed(const char* format, double value) {
  char text[64];
  std::snprintf(text, sizeof text, format, value);
  return text;
}

// An index as GemCad prints it: a whole tooth without decimals, else up to 6 decimals.
std::string index_text(double index) {
  if (on_gear(index)) return printed("%.0f", std::round(index));
  std::string text = printed("%.6f", index);
  while (text.back() == '0') text.pop_back();
  return text;
}

// One token: GemCad's `n` takes the next word, so blanks and control bytes become '_'.
std::string name_token(const std::string& name) {
  std::string token = name;
  for (char& c : token) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte <= 0x20 || byte == 0x7F) c = '_';
  }
  return token;
}

// A header line's text: one line, no control bytes.
std::string header_text(const std::string& text) {
  std::string line = text;
  for (char& c : line) {
    const auto byte = static_cast<unsigned char>(c);
    if ((byte < 0x20 && c != '\t') || byte == 0x7F) c = ' ';
  }
  return line;
}

std::string tier_line(const GearTier& tier, double girdle_radius_mm, const std::string& file) {
  double distance = tier.distance_mm / girdle_radius_mm;
  if (tier.group == "table" || tier.group == "culet") {
    if (!(tier.distance_mm > 0.0)) {
      throw InputError(located(file, "facet " + tier.facets.front().name,
                               "the " + tier.group +
                                   " plane must lie beyond the origin to be written in GemCad "
                                   "(distance > 0)"));
    }
    if (tier.group == "culet") distance = -distance;  // GemCad's culet: angle 0, distance < 0
  }
  std::string line = "a " + printed("%.6f", tier.angle_deg) + " " + printed("%.8f", distance);
  for (const GearFacet& facet : tier.facets) {
    const std::string index = index_text(facet.index);
    line += " " + index;
    // A name the reader would give the index anyway is left out, as GemCad leaves it.
    const std::string name = name_token(facet.name);
    const bool default_name =
        name == gemcad_default_name(tier.group, tier.angle_deg, std::stod(index));
    if (!name.empty() && !default_name) line += " n " + name;
  }
  return line;
}

}  // namespace

std::string format_gemcad_asc(const Stone& stone, const StoneGeometry& geometry,
                              const std::string& file, const AscWriteOptions& options) {
  const double girdle_radius_mm = 0.5 * girdle_diameter_mm(geometry);
  if (!(girdle_radius_mm > 0.0) || !std::isfinite(girdle_radius_mm)) {
    throw InputError(located(file, "facets", "the stone has no girdle width to scale by"));
  }
  GearTierOptions tier_options;
  tier_options.gear = options.gear;
  tier_options.angle_resolution_deg = kAngleResolutionDeg;
  tier_options.distance_resolution_mm = kDistanceResolution * girdle_radius_mm;
  tier_options.index_resolution = kIndexResolution;
  const std::vector<GearTier> tiers = gear_tiers(stone, tier_options, file);

  std::string out = std::string("GemCad 5.0") + kLineEnd;
  out += "g " + std::to_string(options.gear) + " 0.0" + kLineEnd;
  out += std::string("y 1 n") + kLineEnd;  // every index is listed, none left to symmetry
  out += "I " + printed("%.6g", stone.material.index_at(kSodiumDWavelengthNm)) + kLineEnd;
  out += "H " + header_text(stone.name.empty() ? "facetlab stone" : stone.name) + kLineEnd;
  out += "H Girdle diameter " + printed("%.6g", 2.0 * girdle_radius_mm) + " mm" + kLineEnd;
  for (const GearTier& tier : tiers) out += tier_line(tier, girdle_radius_mm, file) + kLineEnd;
  return out;
}

}  // namespace facetlab::forward
