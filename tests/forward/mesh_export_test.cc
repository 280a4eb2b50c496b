#include "forward/mesh_export.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "forward/stone_geometry.h"
#include "tests/forward/test_stones.h"
#include "util/error.h"

namespace facetlab::forward {
namespace {

using test::cuboctahedron;
using test::make_facet;

// A small gem: octagonal girdle prism, 8 crown facets at 35 deg under a table, 8 pavilion
// facets at 41 deg above a small culet, plus a far plane that bounds nothing (redundant), and
// names that are not single tokens. Crown and pavilion sit at the azimuths of the girdle
// corners, so every vertex lies on exactly three planes (four planes through one point in
// exact arithmetic would not survive the rounding of the normals to double).
Stone octagonal_gem() {
  Stone s;
  s.name = "gem & <test>";
  const double crown_rad = 35.0 * M_PI / 180.0;
  const double pavilion_rad = 41.0 * M_PI / 180.0;
  const double corner_radius_mm = 1.0 / std::cos(M_PI / 8.0);  // girdle apothem 1 mm
  const double girdle_half_mm = 0.1;
  s.facets.push_back(make_facet("table", "table", Eigen::Vector3d::UnitZ(), 0.5));
  s.facets.push_back(make_facet("culet", "culet", -Eigen::Vector3d::UnitZ(), 0.95));
  for (int k = 0; k < 8; ++k) {
    const double corner = k * M_PI / 4.0;
    const Eigen::Vector3d radial(std::cos(corner), std::sin(corner), 0.0);
    const Eigen::Vector3d girdle(std::cos(corner + M_PI / 8.0), std::sin(corner + M_PI / 8.0), 0.0);
    const Eigen::Vector3d crown =
        std::sin(crown_rad) * radial + std::cos(crown_rad) * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d pavilion =
        std::sin(pavilion_rad) * radial - std::cos(pavilion_rad) * Eigen::Vector3d::UnitZ();
    // Crown and pavilion planes pass through the girdle corner at z = +-girdle_half_mm.
    s.facets.push_back(
        make_facet(k == 0 ? "crown 1\nx" : "crown" + std::to_string(k + 1), "crown", crown,
                   corner_radius_mm * std::sin(crown_rad) + std::cos(crown_rad) * girdle_half_mm));
    s.facets.push_back(make_facet(
        "pav" + std::to_string(k + 1), "pavilion", pavilion,
        corner_radius_mm * std::sin(pavilion_rad) + std::cos(pavilion_rad) * girdle_half_mm));
    s.facets.push_back(
        make_facet(k == 1 ? "" : "girdle" + std::to_string(k + 1), "girdle", girdle, 1.0));
  }
  s.facets.push_back(make_facet("far#away", "crown", Eigen::Vector3d(0.0, 0.6, 0.8), 50.0));
  return s;
}

StoneGeometry geometry_of(const Stone& stone) {
  return compute_geometry(stone.facets, stone.name);
}

struct ParsedFace {
  std::string group;
  std::vector<int> vertices;  // 0-based
  int normal = -1;            // 0-based, OBJ only
  int facet_index = -1;       // PLY only
};

struct ParsedMesh {
  std::string object;
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3d> normals;
  std::vector<ParsedFace> faces;
  std::vector<std::string> comments;
};

std::vector<std::string> split_words(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// strtod is correctly rounded, so a 17-digit decimal comes back as the same double.
double number(const std::string& word) {
  char* end = nullptr;
  const double value = std::strtod(word.c_str(), &end);
  if (end == word.c_str() || *end != '\0') throw std::runtime_error("not a number: " + word);
  return value;
}

int integer(const std::string& word) {
  char* end = nullptr;
  const long value = std::strtol(word.c_str(), &end, 10);
  if (end == word.c_str() || *end != '\0') throw std::runtime_error("not an integer: " + word);
  return static_cast<int>(value);
}

Eigen::Vector3d vector_at(const std::vector<std::string>& w, size_t first) {
  if (w.size() != first + 3) throw std::runtime_error("expected 3 numbers");
  return {number(w[first]), number(w[first + 1]), number(w[first + 2])};
}

// Reads what format_obj writes: o, v, vn, g, f with "v//vn" corners, # comments.
ParsedMesh parse_obj(const std::string& text) {
  ParsedMesh mesh;
  std::istringstream in(text);
  std::string group;
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      mesh.comments.push_back(line);
      continue;
    }
    const auto w = split_words(line);
    if (w[0] == "o" && w.size() == 2) {
      mesh.object = w[1];
    } else if (w[0] == "v") {
      mesh.vertices.push_back(vector_at(w, 1));
    } else if (w[0] == "vn") {
      mesh.normals.push_back(vector_at(w, 1));
    } else if (w[0] == "g" && w.size() == 2) {
      group = w[1];
    } else if (w[0] == "f") {
      ParsedFace face;
      face.group = group;
      for (size_t k = 1; k < w.size(); ++k) {
        const size_t slashes = w[k].find("//");
        if (slashes == std::string::npos) throw std::runtime_error("corner without normal");
        face.vertices.push_back(integer(w[k].substr(0, slashes)) - 1);
        const int normal = integer(w[k].substr(slashes + 2)) - 1;
        if (face.normal >= 0 && face.normal != normal) throw std::runtime_error("mixed normals");
        face.normal = normal;
      }
      mesh.faces.push_back(face);
    } else {
      throw std::runtime_error("unexpected OBJ line: " + line);
    }
  }
  return mesh;
}

// Reads an ASCII PLY with exactly the header format_ply promises.
ParsedMesh parse_ply(const std::string& text) {
  ParsedMesh mesh;
  std::istringstream in(text);
  std::string line;
  std::vector<std::string> header;
  size_t vertex_count = 0;
  size_t face_count = 0;
  while (std::getline(in, line) && line != "end_header") {
    if (line.rfind("comment ", 0) == 0) {
      mesh.comments.push_back(line);
      continue;
    }
    header.push_back(line);
    const auto w = split_words(line);
    if (w.size() == 3 && w[0] == "element" && w[1] == "vertex") vertex_count = integer(w[2]);
    if (w.size() == 3 && w[0] == "element" && w[1] == "face") face_count = integer(w[2]);
  }
  const std::vector<std::string> expected = {"ply",
                                             "format ascii 1.0",
                                             "element vertex " + std::to_string(vertex_count),
                                             "property double x",
                                             "property double y",
                                             "property double z",
                                             "element face " + std::to_string(face_count),
                                             "property list uchar int vertex_indices",
                                             "property int facet_index"};
  if (header != expected || line != "end_header") throw std::runtime_error("unexpected PLY header");
  for (size_t i = 0; i < vertex_count && std::getline(in, line); ++i) {
    mesh.vertices.push_back(vector_at(split_words(line), 0));
  }
  for (size_t i = 0; i < face_count && std::getline(in, line); ++i) {
    const auto w = split_words(line);
    const size_t corners = static_cast<size_t>(integer(w.at(0)));
    if (w.size() != corners + 2) throw std::runtime_error("face list length mismatch: " + line);
    ParsedFace face;
    for (size_t k = 0; k < corners; ++k) face.vertices.push_back(integer(w[1 + k]));
    face.facet_index = integer(w.back());
    mesh.faces.push_back(face);
  }
  if (mesh.vertices.size() != vertex_count || mesh.faces.size() != face_count) {
    throw std::runtime_error("PLY body shorter than its header");
  }
  if (std::getline(in, line)) throw std::runtime_error("PLY has data after its elements");
  return mesh;
}

// Newell's formula: twice the vector area of a closed polygon; its direction is the normal
// that the right-hand rule gives for the winding.
Eigen::Vector3d vector_area_twice(const std::vector<int>& face,
                                  const std::vector<Eigen::Vector3d>& v) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < face.size(); ++k) sum += v[face[k]].cross(v[face[(k + 1) % face.size()]]);
  return sum;
}

// Divergence theorem with F = x/3: V = sum over faces of (1/3) * (point . vector area);
// fanning each polygon into triangles (p0, pk, pk+1) gives V = (1/6) sum det(p0, pk, pk+1).
double divergence_volume(const ParsedMesh& mesh) {
  double six_volume = 0.0;
  for (const auto& face : mesh.faces) {
    const Eigen::Vector3d& p0 = mesh.vertices[face.vertices[0]];
    for (size_t k = 1; k + 1 < face.vertices.size(); ++k) {
      six_volume +=
          p0.dot(mesh.vertices[face.vertices[k]].cross(mesh.vertices[face.vertices[k + 1]]));
    }
  }
  return six_volume / 6.0;
}

// Closed 2-manifold, consistently oriented: each directed edge a->b occurs once and its
// reverse b->a occurs once, so every undirected edge is used by exactly two faces.
void expect_closed_manifold(const ParsedMesh& mesh) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& face : mesh.faces) {
    for (size_t k = 0; k < face.vertices.size(); ++k) {
      ++directed[{face.vertices[k], face.vertices[(k + 1) % face.vertices.size()]}];
    }
  }
  for (const auto& [edge, count] : directed) {
    EXPECT_EQ(count, 1) << "edge " << edge.first << "->" << edge.second;
    const auto reverse = directed.find({edge.second, edge.first});
    ASSERT_NE(reverse, directed.end()) << "edge " << edge.first << "->" << edge.second;
    EXPECT_EQ(reverse->second, 1);
  }
  EXPECT_FALSE(directed.empty());
}

std::vector<int> drawn_facets(const StoneGeometry& g) {
  std::vector<int> drawn;
  for (size_t i = 0; i < g.facet_polygons.size(); ++i) {
    if (!g.facet_polygons[i].empty()) drawn.push_back(static_cast<int>(i));
  }
  return drawn;
}

void expect_same_vertices(const ParsedMesh& mesh, const StoneGeometry& g) {
  ASSERT_EQ(mesh.vertices.size(), g.vertices_in_stone.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    // Bit for bit (stronger than 1e-12): %.17g and strtod round-trip every double.
    EXPECT_EQ(mesh.vertices[i].x(), g.vertices_in_stone[i].x()) << i;
    EXPECT_EQ(mesh.vertices[i].y(), g.vertices_in_stone[i].y()) << i;
    EXPECT_EQ(mesh.vertices[i].z(), g.vertices_in_stone[i].z()) << i;
  }
}

void expect_outward_windings(const ParsedMesh& mesh, const Stone& stone,
                             const std::vector<int>& facet_of_face) {
  ASSERT_EQ(mesh.faces.size(), facet_of_face.size());
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const Eigen::Vector3d& normal = stone.facets[facet_of_face[f]].normal_in_stone;
    const Eigen::Vector3d area_twice = vector_area_twice(mesh.faces[f].vertices, mesh.vertices);
    EXPECT_GT(area_twice.dot(normal), 0.0) << "face " << f;
    // A planar polygon's vector area is parallel to its plane normal.
    EXPECT_NEAR((area_twice.normalized() - normal).norm(), 0.0, 1e-12) << "face " << f;
  }
}

TEST(MeshExportObj, VerticesRoundTripBitForBit) {
  for (const Stone& stone : {cuboctahedron(), octagonal_gem()}) {
    const StoneGeometry g = geometry_of(stone);
    expect_same_vertices(parse_obj(format_obj(stone, g)), g);
  }
}

TEST(MeshExportObj, FacesAreTheFacetPolygonsOneGroupEach) {
  const Stone stone = cuboctahedron();
  const StoneGeometry g = geometry_of(stone);
  const ParsedMesh mesh = parse_obj(format_obj(stone, g));
  ASSERT_EQ(mesh.faces.size(), 14u);  // 6 squares + 8 triangles
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    EXPECT_EQ(mesh.faces[i].group, stone.facets[i].name);
    EXPECT_EQ(mesh.faces[i].vertices, g.facet_polygons[i]);
    EXPECT_EQ(mesh.faces[i].vertices.size(), stone.facets[i].group == "square" ? 4u : 3u);
    ASSERT_EQ(mesh.faces[i].normal, static_cast<int>(i));
    EXPECT_EQ(mesh.normals[i], stone.facets[i].normal_in_stone);
  }
  EXPECT_EQ(mesh.vertices.size(), 12u);
  EXPECT_EQ(mesh.object, "cuboctahedron");
}

TEST(MeshExportObj, HeaderNamesStoneAndUnits) {
  const Stone stone = cuboctahedron();
  const ParsedMesh mesh = parse_obj(format_obj(stone, geometry_of(stone)));
  ASSERT_GE(mesh.comments.size(), 2u);
  EXPECT_EQ(mesh.comments[0], "# facetlab stone: cuboctahedron");
  EXPECT_NE(mesh.comments[1].find("mm"), std::string::npos);
}

TEST(MeshExportObj, WindingGivesOutwardNormals) {
  for (const Stone& stone : {cuboctahedron(), octagonal_gem()}) {
    const StoneGeometry g = geometry_of(stone);
    expect_outward_windings(parse_obj(format_obj(stone, g)), stone, drawn_facets(g));
  }
}

TEST(MeshExportObj, FacesFormAClosedTwoManifold) {
  for (const Stone& stone : {cuboctahedron(), octagonal_gem()}) {
    const StoneGeometry g = geometry_of(stone);
    const ParsedMesh mesh = parse_obj(format_obj(stone, g));
    expect_closed_manifold(mesh);
    // Euler's formula for a sphere-like polyhedron, counted on the exported mesh.
    std::map<std::pair<int, int>, int> undirected;
    for (const auto& face : mesh.faces) {
      for (size_t k = 0; k < face.vertices.size(); ++k) {
        ++undirected[std::minmax(face.vertices[k], face.vertices[(k + 1) % face.vertices.size()])];
      }
    }
    EXPECT_EQ(static_cast<int>(mesh.vertices.size() - undirected.size() + mesh.faces.size()), 2);
  }
}

TEST(MeshExportObj, DivergenceVolumeMatchesGeometry) {
  const Stone cubo = cuboctahedron();
  const StoneGeometry g_cubo = geometry_of(cubo);
  const double v_cubo = divergence_volume(parse_obj(format_obj(cubo, g_cubo)));
  EXPECT_NEAR(v_cubo / g_cubo.volume_mm3, 1.0, 1e-12);
  EXPECT_NEAR(v_cubo / (20.0 / 3.0), 1.0, 1e-12);  // closed form, see cuboctahedron()

  const Stone gem = octagonal_gem();
  const StoneGeometry g_gem = geometry_of(gem);
  EXPECT_NEAR(divergence_volume(parse_obj(format_obj(gem, g_gem))) / g_gem.volume_mm3, 1.0, 1e-12);
}

TEST(MeshExportObj, RedundantFacetWritesNoFaceAndNoNormal) {
  const Stone stone = octagonal_gem();
  const StoneGeometry g = geometry_of(stone);
  ASSERT_EQ(g.redundant_facets, std::vector<std::string>{"far#away"});
  const ParsedMesh mesh = parse_obj(format_obj(stone, g));
  EXPECT_EQ(mesh.faces.size(), stone.facets.size() - 1);
  EXPECT_EQ(mesh.normals.size(), stone.facets.size() - 1);
  for (const auto& face : mesh.faces) EXPECT_EQ(face.group.find("far"), std::string::npos);
}

TEST(MeshExportObj, NamesBecomeSingleTokens) {
  const Stone stone = octagonal_gem();
  const ParsedMesh mesh = parse_obj(format_obj(stone, geometry_of(stone)));
  // Facet order: table, culet, then per k: crown, pavilion, girdle. "crown 1\nx" is facet 2,
  // the unnamed girdle facet is facet 4 + 3 * 1 = 7.
  EXPECT_EQ(mesh.faces[2].group, "crown_1_x");
  EXPECT_EQ(mesh.faces[7].group, "facet_7");
  EXPECT_EQ(mesh.object, "gem_&_<test>");
}

TEST(MeshExportPly, VerticesRoundTripBitForBit) {
  for (const Stone& stone : {cuboctahedron(), octagonal_gem()}) {
    const StoneGeometry g = geometry_of(stone);
    expect_same_vertices(parse_ply(format_ply(stone, g)), g);
  }
}

TEST(MeshExportPly, FacesAreFacetPolygonsWithFacetIndex) {
  const Stone stone = octagonal_gem();
  const StoneGeometry g = geometry_of(stone);
  const ParsedMesh mesh = parse_ply(format_ply(stone, g));
  const std::vector<int> drawn = drawn_facets(g);
  ASSERT_EQ(mesh.faces.size(), drawn.size());
  ASSERT_EQ(drawn.size(), stone.facets.size() - 1);  // the far plane is redundant
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    EXPECT_EQ(mesh.faces[f].facet_index, drawn[f]);
    EXPECT_EQ(mesh.faces[f].vertices, g.facet_polygons[drawn[f]]);
  }
  // One comment per facet, the redundant one marked.
  int facet_comments = 0;
  for (const auto& c : mesh.comments) facet_comments += c.rfind("comment facet ", 0) == 0 ? 1 : 0;
  EXPECT_EQ(facet_comments, static_cast<int>(stone.facets.size()));
  EXPECT_EQ(mesh.comments.back(), "comment facet 26: far#away (group crown) redundant, no face");
  EXPECT_EQ(mesh.comments[0], "comment facetlab stone: gem & <test>");
}

TEST(MeshExportPly, NewlineInNameCannotBreakTheHeader) {
  const Stone stone = octagonal_gem();
  const ParsedMesh mesh = parse_ply(format_ply(stone, geometry_of(stone)));  // throws if broken
  bool found = false;
  for (const auto& c : mesh.comments)
    found = found || c == "comment facet 2: crown 1 x (group crown)";
  EXPECT_TRUE(found);
}

TEST(MeshExportPly, WindingManifoldAndVolume) {
  for (const Stone& stone : {cuboctahedron(), octagonal_gem()}) {
    const StoneGeometry g = geometry_of(stone);
    const ParsedMesh mesh = parse_ply(format_ply(stone, g));
    expect_outward_windings(mesh, stone, drawn_facets(g));
    expect_closed_manifold(mesh);
    EXPECT_NEAR(divergence_volume(mesh) / g.volume_mm3, 1.0, 1e-12);
  }
}

// A uchar list holds at most 255 indices. The polygons need not close a solid for this.
StoneGeometry geometry_with_ngon(const Stone& stone, int corners) {
  StoneGeometry g;
  g.facet_polygons.resize(stone.facets.size());
  for (int k = 0; k < corners; ++k) {
    const double angle = 2.0 * M_PI * k / corners;
    g.vertices_in_stone.emplace_back(std::cos(angle), std::sin(angle), 0.0);
    g.facet_polygons[0].push_back(k);
  }
  return g;
}

TEST(MeshExportPly, PolygonOf255CornersFitsAndOf256IsRejected) {
  const Stone stone = cuboctahedron();
  const ParsedMesh mesh = parse_ply(format_ply(stone, geometry_with_ngon(stone, 255)));
  ASSERT_EQ(mesh.faces.size(), 1u);
  EXPECT_EQ(mesh.faces[0].vertices.size(), 255u);
  EXPECT_THROW(format_ply(stone, geometry_with_ngon(stone, 256)), InputError);
  // OBJ has no such limit.
  EXPECT_EQ(parse_obj(format_obj(stone, geometry_with_ngon(stone, 256))).faces[0].vertices.size(),
            256u);
}

TEST(MeshExport, RejectsGeometryOfAnotherStone) {
  const Stone cubo = cuboctahedron();
  const StoneGeometry g_gem = geometry_of(octagonal_gem());
  EXPECT_THROW(format_obj(cubo, g_gem), std::invalid_argument);
  EXPECT_THROW(format_ply(cubo, g_gem), std::invalid_argument);

  StoneGeometry bad_index = geometry_of(cubo);
  bad_index.facet_polygons[3][1] = static_cast<int>(bad_index.vertices_in_stone.size());
  EXPECT_THROW(format_obj(cubo, bad_index), std::invalid_argument);
  bad_index.facet_polygons[3][1] = -1;
  EXPECT_THROW(format_ply(cubo, bad_index), std::invalid_argument);

  StoneGeometry two_corners = geometry_of(cubo);
  two_corners.facet_polygons[0].resize(2);
  EXPECT_THROW(format_obj(cubo, two_corners), std::invalid_argument);
}

}  // namespace
}  // namespace facetlab::forward
