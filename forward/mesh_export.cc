#include "forward/mesh_export.h"

#include <cstdio>
#include <stdexcept>

#include "util/error.h"

namespace facetlab::forward {
namespace {

// 17 significant digits round-trip every IEEE double through a correctly rounded strtod.
std::string exact_number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

std::string exact_vector(const Eigen::Vector3d& v) {
  return exact_number(v.x()) + " " + exact_number(v.y()) + " " + exact_number(v.z());
}

// A name as one token: OBJ splits "g" names at white space and some readers cut lines at '#'.
std::string token(const std::string& name, const std::string& fallback) {
  if (name.empty()) return fallback;
  std::string out = name;
  for (char& c : out) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u <= 0x20 || u == 0x7f || c == '#') c = '_';
  }
  return out;
}

// A name inside a comment line: only line breaks (and other controls) would end the comment.
std::string comment_text(const std::string& name) {
  std::string out = name;
  for (char& c : out) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) c = ' ';
  }
  return out;
}

int drawn_facet_count(const StoneGeometry& geometry) {
  int count = 0;
  for (const auto& polygon : geometry.facet_polygons) count += polygon.empty() ? 0 : 1;
  return count;
}

}  // namespace

void check_export_geometry(const Stone& stone, const StoneGeometry& geometry) {
  if (geometry.facet_polygons.size() != stone.facets.size()) {
    throw std::invalid_argument(
        "export: geometry has " + std::to_string(geometry.facet_polygons.size()) +
        " facet polygons for a stone of " + std::to_string(stone.facets.size()) + " facets");
  }
  const int vertex_count = static_cast<int>(geometry.vertices_in_stone.size());
  for (const auto& polygon : geometry.facet_polygons) {
    if (!polygon.empty() && polygon.size() < 3) {
      throw std::invalid_argument("export: a facet polygon has fewer than 3 corners");
    }
    for (int v : polygon) {
      if (v < 0 || v >= vertex_count) {
        throw std::invalid_argument("export: facet polygon names vertex " + std::to_string(v) +
                                    " of " + std::to_string(vertex_count));
      }
    }
  }
}

std::string format_obj(const Stone& stone, const StoneGeometry& geometry) {
  check_export_geometry(stone, geometry);
  std::string out;
  out += "# facetlab stone: " + comment_text(stone.name) + "\n";
  out += "# units: mm, stone frame; faces counter-clockwise seen from outside\n";
  out += "# " + std::to_string(geometry.vertices_in_stone.size()) + " vertices, " +
         std::to_string(drawn_facet_count(geometry)) + " facets\n";
  out += "o " + token(stone.name, "stone") + "\n";
  for (const auto& v : geometry.vertices_in_stone) out += "v " + exact_vector(v) + "\n";
  for (size_t i = 0; i < stone.facets.size(); ++i) {
    if (!geometry.facet_polygons[i].empty()) {
      out += "vn " + exact_vector(stone.facets[i].normal_in_stone) + "\n";
    }
  }
  int normal_number = 0;  // 1-based, counts only the facets written above
  for (size_t i = 0; i < stone.facets.size(); ++i) {
    const auto& polygon = geometry.facet_polygons[i];
    if (polygon.empty()) {
      out += "# facet " + std::to_string(i) + " '" + comment_text(stone.facets[i].name) +
             "' is redundant: no face\n";
      continue;
    }
    ++normal_number;
    out += "g " + token(stone.facets[i].name, "facet_" + std::to_string(i)) + "\n";
    out += "f";
    for (int v : polygon) {
      out += " " + std::to_string(v + 1) + "//" + std::to_string(normal_number);
    }
    out += "\n";
  }
  return out;
}

std::string format_ply(const Stone& stone, const StoneGeometry& geometry) {
  check_export_geometry(stone, geometry);
  for (size_t i = 0; i < stone.facets.size(); ++i) {
    if (geometry.facet_polygons[i].size() > 255) {
      throw InputError(located(stone.name, "facet '" + stone.facets[i].name + "'",
                               "has " + std::to_string(geometry.facet_polygons[i].size()) +
                                   " corners, more than a PLY uchar vertex list holds (255)"));
    }
  }
  std::string out;
  out += "ply\nformat ascii 1.0\n";
  out += "comment facetlab stone: " + comment_text(stone.name) + "\n";
  out += "comment units: mm, stone frame; faces counter-clockwise seen from outside\n";
  for (size_t i = 0; i < stone.facets.size(); ++i) {
    const Facet& f = stone.facets[i];
    out += "comment facet " + std::to_string(i) + ": " + comment_text(f.name) + " (group " +
           comment_text(f.group) + ")" +
           (geometry.facet_polygons[i].empty() ? " redundant, no face" : "") + "\n";
  }
  out += "element vertex " + std::to_string(geometry.vertices_in_stone.size()) + "\n";
  out += "property double x\nproperty double y\nproperty double z\n";
  out += "element face " + std::to_string(drawn_facet_count(geometry)) + "\n";
  out += "property list uchar int vertex_indices\nproperty int facet_index\n";
  out += "end_header\n";
  for (const auto& v : geometry.vertices_in_stone) out += exact_vector(v) + "\n";
  for (size_t i = 0; i < stone.facets.size(); ++i) {
    const auto& polygon = geometry.facet_polygons[i];
    if (polygon.empty()) continue;
    out += std::to_string(polygon.size());
    for (int v : polygon) out += " " + std::to_string(v);
    out += " " + std::to_string(i) + "\n";
  }
  return out;
}

}  // namespace facetlab::forward
