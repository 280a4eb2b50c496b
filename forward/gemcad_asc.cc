// GemCad text design reader (.asc).
//
// Records (one per line, first token names the record; docs/formats.md lists them):
//   GemCad <version>                  file signature; the version is not needed
//   g <gear> <location>               index gear (integer teeth, sign = direction) and offset
//   y <symmetry> [y|n]                symmetry the designer used; the tiers already list
//                                     every index it produces, so it is checked and ignored
//   I <refractive index>              the design's refractive index (default 1.54 when absent,
//                                     GemCad's default, quartz)
//   H <text>, F <text>                header and footnote lines; the first non-empty H line
//                                     becomes Stone::name
//   a <angle_deg> <distance> <items>  one tier; items are indices (fractional allowed),
//                                     `n <name>` naming the index before it, and `G <text>`
//                                     with the cutting instructions
// A line whose first token is a number, `n` or `G` continues the tier above it.
//
// Choices where the files leave room:
// - `G` takes the rest of the line: GemCad writes it last ("G Meet 1-2-G1"), and the text
//   has spaces. `n` takes exactly one token, even "G" (a real file names a girdle tier "G").
// - Unknown record letters are rejected: every record GemCad writes is listed above, and
//   silently skipping a mistyped tier would give a different stone without a word.
// - Text is UTF-8 when the whole file is valid UTF-8, else Windows-1252 (what GemCad for
//   Windows writes), converted to UTF-8; the 5 bytes Windows-1252 leaves undefined become
//   U+FFFD. Control bytes other than tab mean the file is not text and are rejected.
// - Line ends LF, CRLF or a lone CR all end a line, so line numbers agree with editors.

#include "forward/gemcad_asc.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <set>
#include <string_view>
#include <system_error>
#include <vector>

#include "forward/stone_geometry.h"
#include "util/error.h"
#include "util/math.h"

namespace facetlab::forward {
namespace {

constexpr double kDefaultRefractiveIndex = 1.54;
// Real designs have a few hundred facets; the cap keeps a hostile file from asking the
// exact polyhedron code for millions of planes.
constexpr size_t kMaxFacets = 10000;
constexpr double kMaxGearTeeth = 100000.0;

// ---------------------------------------------------------------------------------------
// Text decoding

// Length of the UTF-8 sequence starting at bytes[i], or 0 if it is not a valid one
// (overlong forms, surrogates and code points above U+10FFFF are invalid).
size_t utf8_sequence_length(std::string_view bytes, size_t i) {
  const auto byte = [&](size_t k) { return static_cast<unsigned char>(bytes[k]); };
  const unsigned char lead = byte(i);
  if (lead < 0x80) return 1;
  size_t length = 0;
  unsigned char low = 0x80, high = 0xBF;  // allowed range of the first continuation byte
  if (lead >= 0xC2 && lead <= 0xDF) {
    length = 2;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    length = 3;
    if (lead == 0xE0) low = 0xA0;
    if (lead == 0xED) high = 0x9F;
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    length = 4;
    if (lead == 0xF0) low = 0x90;
    if (lead == 0xF4) high = 0x8F;
  } else {
    return 0;
  }
  if (i + length > bytes.size()) return 0;
  if (byte(i + 1) < low || byte(i + 1) > high) return 0;
  for (size_t k = 2; k < length; ++k) {
    if (byte(i + k) < 0x80 || byte(i + k) > 0xBF) return 0;
  }
  return length;
}

bool is_valid_utf8(std::string_view bytes) {
  for (size_t i = 0; i < bytes.size();) {
    const size_t length = utf8_sequence_length(bytes, i);
    if (length == 0) return false;
    i += length;
  }
  return true;
}

void append_utf8(std::string& out, char32_t code_point) {
  if (code_point < 0x80) {
    out += static_cast<char>(code_point);
  } else if (code_point < 0x800) {
    out += static_cast<char>(0xC0 | (code_point >> 6));
    out += static_cast<char>(0x80 | (code_point & 0x3F));
  } else {
    out += static_cast<char>(0xE0 | (code_point >> 12));
    out += static_cast<char>(0x80 | ((code_point >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (code_point & 0x3F));
  }
}

// Windows-1252 differs from Latin-1 only in 0x80..0x9F (Microsoft's published table).
char32_t windows1252_code_point(unsigned char byte) {
  static constexpr char32_t kHigh[32] = {
      0x20AC, 0xFFFD, 0x201A, 0x0192, 0x201E, 0x2026, 0x2020, 0x2021, 0x02C6, 0x2030, 0x0160,
      0x2039, 0x0152, 0xFFFD, 0x017D, 0xFFFD, 0xFFFD, 0x2018, 0x2019, 0x201C, 0x201D, 0x2022,
      0x2013, 0x2014, 0x02DC, 0x2122, 0x0161, 0x203A, 0x0153, 0xFFFD, 0x017E, 0x0178};
  if (byte >= 0x80 && byte <= 0x9F) return kHigh[byte - 0x80];
  return byte;
}

std::string windows1252_to_utf8(std::string_view bytes) {
  std::string out;
  out.reserve(bytes.size() + bytes.size() / 8);
  for (char c : bytes) append_utf8(out, windows1252_code_point(static_cast<unsigned char>(c)));
  return out;
}

std::string text_as_utf8(std::string_view bytes) {
  constexpr std::string_view kBom = "\xEF\xBB\xBF";
  if (bytes.substr(0, kBom.size()) == kBom) bytes.remove_prefix(kBom.size());
  if (is_valid_utf8(bytes)) return std::string(bytes);
  return windows1252_to_utf8(bytes);
}

std::vector<std::string_view> split_lines(std::string_view text) {
  std::vector<std::string_view> lines;
  size_t start = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '\n' && text[i] != '\r') continue;
    lines.push_back(text.substr(start, i - start));
    if (text[i] == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
    start = i + 1;
  }
  if (start < text.size()) lines.push_back(text.substr(start));
  return lines;
}

// ---------------------------------------------------------------------------------------
// Tokens and numbers

struct Where {
  const std::string& file;
  int line;
};

[[noreturn]] void fail(const Where& where, const std::string& problem) {
  throw InputError(located(where.file, "line " + std::to_string(where.line), problem));
}

bool is_blank(char c) {
  return c == ' ' || c == '\t';
}

struct Token {
  std::string_view text;
  size_t end = 0;  // offset just past the token in its line
};

std::vector<Token> split_tokens(std::string_view line) {
  std::vector<Token> tokens;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_blank(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !is_blank(line[i])) ++i;
    if (i > start) tokens.push_back({line.substr(start, i - start), i});
  }
  return tokens;
}

std::string trimmed(std::string_view text) {
  while (!text.empty() && is_blank(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_blank(text.back())) text.remove_suffix(1);
  return std::string(text);
}

// Text of the line after the token, without the blanks around it.
std::string rest_of_line(std::string_view line, const Token& token) {
  return trimmed(line.substr(token.end));
}

// A token for an error message, in quotes and cut short so that one line stays one line.
std::string quoted(std::string_view token) {
  constexpr size_t kShown = 40;
  if (token.size() <= kShown) return "'" + std::string(token) + "'";
  return "'" + std::string(token.substr(0, kShown)) + "...'";
}

void reject_control_bytes(std::string_view line, const Where& where) {
  for (char c : line) {
    const auto byte = static_cast<unsigned char>(c);
    if ((byte < 0x20 && c != '\t') || byte == 0x7F) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02X", byte);
      fail(where, std::string("control byte ") + hex + ": not a GemCad text design");
    }
  }
}

bool looks_numeric(std::string_view token) {
  if (token.empty()) return false;
  const char c = token.front();
  return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.';
}

// Locale-independent parse of the whole token; "+1.5" is accepted as GemCad might print it.
std::optional<double> to_double(std::string_view token) {
  if (!token.empty() && token.front() == '+') {
    token.remove_prefix(1);
    if (!token.empty() && token.front() == '-') return std::nullopt;
  }
  double value = 0.0;
  const char* end = token.data() + token.size();
  const auto [stop, error] = std::from_chars(token.data(), end, value);
  if (error != std::errc() || stop != end) return std::nullopt;
  return value;
}

double parse_finite(std::string_view token, const std::string& what, const Where& where) {
  const std::optional<double> value = to_double(token);
  if (!value || !std::isfinite(*value)) {
    fail(where, what + " must be a finite number, got " + quoted(token));
  }
  return *value;
}

void expect_token_count(const std::vector<Token>& tokens, size_t low, size_t high,
                        const std::string& usage, const Where& where) {
  if (tokens.size() < low || tokens.size() > high) fail(where, "expected '" + usage + "'");
}

// ---------------------------------------------------------------------------------------
// The design as the file states it

struct Gear {
  double teeth = 0.0;  // integral, non-zero; negative = indices run clockwise
  double location = 0.0;
};

struct TierIndex {
  double index = 0.0;
  std::string name;  // empty when the file names none
  int line = 0;
};

struct Tier {
  int line = 0;
  double angle_deg = 0.0;
  double distance = 0.0;
  std::vector<TierIndex> indices;
  std::string instructions;
};

struct Design {
  std::optional<Gear> gear;
  double refractive_index = kDefaultRefractiveIndex;
  std::vector<std::string> headers;
  std::vector<std::string> footnotes;
  std::vector<Tier> tiers;
};

Gear parse_gear(const std::vector<Token>& tokens, const Where& where) {
  expect_token_count(tokens, 3, 3, "g <gear> <location>", where);
  Gear gear;
  gear.teeth = parse_finite(tokens[1].text, "index gear", where);
  if (gear.teeth == 0.0 || gear.teeth != std::round(gear.teeth) ||
      std::abs(gear.teeth) > kMaxGearTeeth) {
    fail(where,
         "index gear must be a non-zero whole number of teeth, got " + quoted(tokens[1].text));
  }
  gear.location = parse_finite(tokens[2].text, "index gear location", where);
  return gear;
}

void check_symmetry(const std::vector<Token>& tokens, const Where& where) {
  expect_token_count(tokens, 2, 3, "y <symmetry> <mirror y/n>", where);
  const double symmetry = parse_finite(tokens[1].text, "symmetry", where);
  if (symmetry < 1.0 || symmetry != std::round(symmetry) || symmetry > kMaxGearTeeth) {
    fail(where, "symmetry must be a whole number >= 1, got " + quoted(tokens[1].text));
  }
  if (tokens.size() == 3 && tokens[2].text != "y" && tokens[2].text != "n") {
    fail(where, "mirror flag must be 'y' or 'n', got " + quoted(tokens[2].text));
  }
}

double parse_refractive_index(const std::vector<Token>& tokens, const Where& where) {
  expect_token_count(tokens, 2, 2, "I <refractive index>", where);
  const double n = parse_finite(tokens[1].text, "refractive index", where);
  if (n < 1.0) fail(where, "refractive index must be at least 1, got " + quoted(tokens[1].text));
  return n;
}

// Adds the index items of tokens[first..] (on `line`) to the tier.
void parse_tier_items(std::string_view line, const std::vector<Token>& tokens, size_t first,
                      Tier& tier, size_t& facet_count, const Where& where) {
  for (size_t k = first; k < tokens.size(); ++k) {
    const std::string_view item = tokens[k].text;
    if (item == "G") {
      if (!tier.instructions.empty()) tier.instructions += ' ';
      tier.instructions += rest_of_line(line, tokens[k]);
      return;
    }
    if (item == "n") {
      if (tier.indices.empty()) fail(where, "'n <name>' before any index of the tier");
      if (k + 1 >= tokens.size()) fail(where, "'n' without a name");
      TierIndex& named = tier.indices.back();
      if (!named.name.empty()) {
        fail(where,
             "index already named '" + named.name + "', second name " + quoted(tokens[k + 1].text));
      }
      named.name = std::string(tokens[++k].text);
      continue;
    }
    if (!looks_numeric(item)) {
      fail(where, "expected an index, 'n <name>' or 'G <text>', got " + quoted(item));
    }
    if (++facet_count > kMaxFacets) {
      fail(where, "more than " + std::to_string(kMaxFacets) + " facets: not a gem design");
    }
    tier.indices.push_back({parse_finite(item, "index", where), {}, where.line});
  }
}

Tier parse_tier_start(std::string_view line, const std::vector<Token>& tokens, size_t& facet_count,
                      const Where& where) {
  if (tokens.size() < 3) fail(where, "expected 'a <angle_deg> <distance> <index>...'");
  Tier tier;
  tier.line = where.line;
  tier.angle_deg = parse_finite(tokens[1].text, "tier angle", where);
  if (std::abs(tier.angle_deg) > 90.0) {
    fail(where, "tier angle must lie within -90..90 degrees, got " + quoted(tokens[1].text));
  }
  tier.distance = parse_finite(tokens[2].text, "tier distance", where);
  parse_tier_items(line, tokens, 3, tier, facet_count, where);
  return tier;
}

void check_tiers_have_indices(const Design& design, const std::string& file) {
  for (const Tier& tier : design.tiers) {
    if (tier.indices.empty()) fail({file, tier.line}, "tier without indices");
  }
}

Design parse_design(const std::string& text, const std::string& file) {
  const std::vector<std::string_view> lines = split_lines(text);
  Design design;
  size_t facet_count = 0;
  bool in_tier = false;  // the last record was a tier, so continuation lines may follow
  int last_line = 0;
  for (size_t i = 0; i < lines.size(); ++i) {
    const Where where{file, static_cast<int>(i + 1)};
    reject_control_bytes(lines[i], where);
    const std::vector<Token> tokens = split_tokens(lines[i]);
    if (tokens.empty()) continue;
    last_line = where.line;
    const std::string_view record = tokens[0].text;
    const bool continuation = looks_numeric(record) || record == "n" || record == "G";
    if (continuation) {
      if (!in_tier)
        fail(where,
             "continuation of a tier (" + quoted(record) + ") without an 'a' record above it");
      parse_tier_items(lines[i], tokens, 0, design.tiers.back(), facet_count, where);
      continue;
    }
    in_tier = false;
    if (record == "a") {
      design.tiers.push_back(parse_tier_start(lines[i], tokens, facet_count, where));
      in_tier = true;
    } else if (record == "g") {
      if (design.gear) fail(where, "second 'g' record: a design has one index gear");
      design.gear = parse_gear(tokens, where);
    } else if (record == "y") {
      check_symmetry(tokens, where);
    } else if (record == "I") {
      design.refractive_index = parse_refractive_index(tokens, where);
    } else if (record == "H") {
      design.headers.push_back(rest_of_line(lines[i], tokens[0]));
    } else if (record == "F") {
      design.footnotes.push_back(rest_of_line(lines[i], tokens[0]));
    } else if (record != "GemCad") {
      fail(where, "unknown record " + quoted(record) + " (GemCad records: GemCad g y I H F a)");
    }
  }
  if (last_line == 0) fail({file, 1}, "empty file: no GemCad records");
  if (design.tiers.empty())
    fail({file, last_line}, "no 'a' tier records: the design has no facets");
  if (!design.gear) {
    fail({file, design.tiers.front().line},
         "no 'g <gear> <location>' record: the indices have no gear");
  }
  check_tiers_have_indices(design, file);
  return design;
}

// ---------------------------------------------------------------------------------------
// Facets

// Azimuth of the facet's outward normal, counter-clockwise from +x seen from above the crown
// (+z). GemCad's manual (Index gear key, Top View): the `location` index is drawn at the
// bottom of the Top View, i.e. toward -y, and indices increase counter-clockwise for a gear
// with a positive number of teeth and clockwise for a negative one. So
// azimuth = -90 deg + (index - location) * 360 deg / gear, and GemCad's usual "g -96 48"
// puts index 96 at the top (+y) and 24 at the right (+x), as on a faceting machine dial.
// Crown and pavilion tiers share this frame (a design's pavilion and crown mains at the
// same index lie one above the other).
double azimuth_rad(double index, const Gear& gear) {
  const double turns = (index - gear.location) / gear.teeth;
  return 2.0 * kPi * turns - 0.5 * kPi;
}

std::string group_of(const Tier& tier) {
  if (tier.angle_deg == 0.0) return tier.distance < 0.0 ? "culet" : "table";
  if (std::abs(tier.angle_deg) == 90.0) return "girdle";
  return tier.angle_deg > 0.0 ? "crown" : "pavilion";
}

// The GemCad angle is the facet's inclination from the table plane, so the normal leans
// that far from the z axis: up (+z) for crown facets, down (-z) for pavilion facets.
Eigen::Vector3d normal_of(const Tier& tier, double azimuth) {
  const std::string group = group_of(tier);
  if (group == "table") return Eigen::Vector3d::UnitZ();
  if (group == "culet") return -Eigen::Vector3d::UnitZ();
  if (group == "girdle") return {std::cos(azimuth), std::sin(azimuth), 0.0};
  const double inclination = std::abs(tier.angle_deg) * kPi / 180.0;
  const double up = group == "crown" ? 1.0 : -1.0;
  const Eigen::Vector3d normal(std::sin(inclination) * std::cos(azimuth),
                               std::sin(inclination) * std::sin(azimuth),
                               up * std::cos(inclination));
  return normal.normalized();
}

// The name itself if free, else the first free of name_2, name_3, ...
std::string unique_name(const std::string& name, std::set<std::string>& used) {
  std::string candidate = name;
  for (int suffix = 2; used.count(candidate) != 0; ++suffix) {
    candidate = name + "_" + std::to_string(suffix);
  }
  used.insert(candidate);
  return candidate;
}

std::vector<Facet> facets_of(const Design& design, const std::string& file) {
  std::vector<Facet> facets;
  std::set<std::string> used_names;
  for (const Tier& tier : design.tiers) {
    for (const TierIndex& entry : tier.indices) {
      Facet facet;
      facet.group = group_of(tier);
      const double azimuth = azimuth_rad(entry.index, *design.gear);
      // (index - location) overflows for indices near the double range.
      if (!std::isfinite(azimuth)) fail({file, entry.line}, "index too large for its gear");
      facet.normal_in_stone = normal_of(tier, azimuth);
      // A culet is written with a negative distance; its plane is -z . x <= |d|.
      facet.distance_mm = std::abs(tier.angle_deg) == 0.0 ? std::abs(tier.distance) : tier.distance;
      const std::string wanted = entry.name.empty()
                                     ? gemcad_default_name(facet.group, tier.angle_deg, entry.index)
                                     : entry.name;
      facet.name = unique_name(wanted, used_names);
      facets.push_back(facet);
    }
  }
  return facets;
}

double girdle_radius(const StoneGeometry& geometry) {
  double radius = 0.0;
  for (const Eigen::Vector3d& v : geometry.vertices_in_stone) {
    radius = std::max(radius, std::hypot(v.x(), v.y()));
  }
  return radius;
}

// GemCad distances are relative: scaling every plane distance by k scales the solid by k
// about the origin, so one factor brings the girdle to the requested diameter.
void scale_to_girdle_diameter(std::vector<Facet>& facets, const std::string& file,
                              double girdle_diameter_mm) {
  const StoneGeometry geometry = compute_geometry(facets, file);  // throws if not a solid
  const double radius = girdle_radius(geometry);
  const double factor = girdle_diameter_mm / (2.0 * radius);
  if (!(radius > 0.0) || !std::isfinite(factor)) {
    throw InputError(located(file, "facets", "the design has no girdle width to scale"));
  }
  for (Facet& facet : facets) facet.distance_mm *= factor;
}

}  // namespace

std::string gemcad_default_name(const std::string& group, double angle_deg, double index) {
  char text[96];
  std::snprintf(text, sizeof text, "%s_a%.2f_i%.10g", group.c_str(), std::abs(angle_deg), index);
  return text;
}

Stone parse_gemcad_asc(const std::string& bytes, const std::string& file,
                       const AscOptions& options) {
  if (!std::isfinite(options.girdle_diameter_mm) || options.girdle_diameter_mm <= 0.0) {
    throw InputError(located(
        file, "girdle diameter",
        "must be a positive number of mm, got " + std::to_string(options.girdle_diameter_mm)));
  }
  const Design design = parse_design(text_as_utf8(bytes), file);
  Stone stone;
  for (const std::string& header : design.headers) {
    if (!header.empty()) {
      stone.name = header;
      break;
    }
  }
  stone.material.name.clear();
  stone.material.refractive_index.kind = RefractiveIndexModel::Kind::kConstant;
  stone.material.refractive_index.constant = design.refractive_index;
  stone.material.absorption = AbsorptionModel{};
  stone.facets = facets_of(design, file);
  scale_to_girdle_diameter(stone.facets, file, options.girdle_diameter_mm);
  return stone;
}

}  // namespace facetlab::forward
