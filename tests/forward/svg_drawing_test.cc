#include "forward/svg_drawing.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "forward/cuts.h"
#include "forward/stone_geometry.h"
#include "tests/forward/test_stones.h"
#include "util/error.h"

namespace facetlab::forward {
namespace {

using test::cuboctahedron;
using test::make_facet;

// Octagonal gem: girdle prism (apothem 1 mm), 8 crown facets at 35 deg under a table, 8
// pavilion facets at 41 deg above a culet; crown and pavilion at the girdle corners' azimuths
// so that every vertex lies on exactly three planes. Two girdle facets get n_z = +-1e-17, a
// rounding-level tilt that a cut generator's cos(pi/2) produces: seen edge-on from above.
Stone octagonal_gem() {
  Stone s;
  s.name = "gem";
  const double crown_rad = 35.0 * M_PI / 180.0;
  const double pavilion_rad = 41.0 * M_PI / 180.0;
  const double corner_radius_mm = 1.0 / std::cos(M_PI / 8.0);
  const double girdle_half_mm = 0.1;
  s.facets.push_back(make_facet("table", "table", Eigen::Vector3d::UnitZ(), 0.5));
  s.facets.push_back(make_facet("culet", "culet", -Eigen::Vector3d::UnitZ(), 0.95));
  for (int k = 0; k < 8; ++k) {
    const double corner = k * M_PI / 4.0;
    const Eigen::Vector3d radial(std::cos(corner), std::sin(corner), 0.0);
    const double tilt = k == 2 ? 1e-17 : (k == 5 ? -1e-17 : 0.0);
    const Eigen::Vector3d girdle(std::cos(corner + M_PI / 8.0), std::sin(corner + M_PI / 8.0),
                                 tilt);
    s.facets.push_back(
        make_facet("crown" + std::to_string(k + 1), "crown",
                   std::sin(crown_rad) * radial + std::cos(crown_rad) * Eigen::Vector3d::UnitZ(),
                   corner_radius_mm * std::sin(crown_rad) + std::cos(crown_rad) * girdle_half_mm));
    s.facets.push_back(make_facet(
        "pav" + std::to_string(k + 1), "pavilion",
        std::sin(pavilion_rad) * radial - std::cos(pavilion_rad) * Eigen::Vector3d::UnitZ(),
        corner_radius_mm * std::sin(pavilion_rad) + std::cos(pavilion_rad) * girdle_half_mm));
    s.facets.push_back(make_facet("girdle" + std::to_string(k + 1), "girdle", girdle, 1.0));
  }
  return s;
}

StoneGeometry geometry_of(const Stone& stone) {
  return compute_geometry(stone.facets, stone.name);
}

// ---- A small XML 1.0 reader: enough to prove well-formedness of what the drawing writes ----

struct Element {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::vector<std::unique_ptr<Element>> children;
  std::string text;  // character data directly inside, entities resolved
};

class XmlReader {
 public:
  explicit XmlReader(const std::string& text) : text_(text) {}

  // Throws std::runtime_error at the first violation of well-formedness it checks.
  std::unique_ptr<Element> document() {
    if (text_.compare(0, 5, "<?xml") == 0) skip_past("?>");
    skip_misc();
    if (!peek('<')) fail("no root element");
    auto root = element();
    skip_misc();
    if (at_ != text_.size()) fail("content after the root element");
    return root;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(what + " at byte " + std::to_string(at_));
  }
  bool peek(char c) const { return at_ < text_.size() && text_[at_] == c; }
  bool starts(const char* s) const {
    return text_.compare(at_, std::char_traits<char>::length(s), s) == 0;
  }
  void expect(char c) {
    if (!peek(c)) fail(std::string("expected '") + c + "'");
    ++at_;
  }
  void skip_past(const char* end) {
    const size_t found = text_.find(end, at_);
    if (found == std::string::npos) fail(std::string("unterminated, no ") + end);
    at_ = found + std::char_traits<char>::length(end);
  }
  void skip_space() {
    while (at_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[at_]))) ++at_;
  }
  void skip_misc() {
    for (skip_space(); starts("<!--"); skip_space()) skip_past("-->");
  }
  std::string name() {
    const size_t begin = at_;
    while (at_ < text_.size() &&
           (std::isalnum(static_cast<unsigned char>(text_[at_])) || text_[at_] == '-' ||
            text_[at_] == '_' || text_[at_] == ':' || text_[at_] == '.')) {
      ++at_;
    }
    if (at_ == begin) fail("expected a name");
    return text_.substr(begin, at_ - begin);
  }
  // Character data up to `stop`; '&' must start one of the five entities or a character
  // reference, and a raw '<' cannot occur (the caller stops there).
  std::string characters(char stop) {
    std::string out;
    while (at_ < text_.size() && text_[at_] != stop && text_[at_] != '<') {
      if (text_[at_] != '&') {
        out += text_[at_++];
        continue;
      }
      const size_t semicolon = text_.find(';', at_);
      if (semicolon == std::string::npos) fail("'&' without ';'");
      const std::string entity = text_.substr(at_ + 1, semicolon - at_ - 1);
      static const std::map<std::string, std::string> named = {
          {"amp", "&"}, {"lt", "<"}, {"gt", ">"}, {"quot", "\""}, {"apos", "'"}};
      if (named.count(entity)) {
        out += named.at(entity);
      } else {
        fail("unknown entity &" + entity + ";");
      }
      at_ = semicolon + 1;
    }
    return out;
  }
  std::unique_ptr<Element> element() {
    expect('<');
    auto e = std::make_unique<Element>();
    e->name = name();
    for (;;) {
      skip_space();
      if (starts("/>")) {
        at_ += 2;
        return e;
      }
      if (peek('>')) break;
      const std::string attribute = name();
      skip_space();
      expect('=');
      skip_space();
      if (!peek('"') && !peek('\'')) fail("unquoted attribute value");
      const char quote = text_[at_++];
      const std::string value = characters(quote);
      expect(quote);
      if (!e->attributes.emplace(attribute, value).second) fail("duplicate attribute " + attribute);
    }
    expect('>');
    for (;;) {
      e->text += characters('<');
      if (at_ >= text_.size()) fail("unclosed <" + e->name + ">");
      if (starts("<!--")) {
        skip_past("-->");
      } else if (starts("</")) {
        at_ += 2;
        if (name() != e->name) fail("mismatched end tag for <" + e->name + ">");
        skip_space();
        expect('>');
        return e;
      } else {
        e->children.push_back(element());
      }
    }
  }

  const std::string& text_;
  size_t at_ = 0;
};

std::unique_ptr<Element> parse_svg(const std::string& text) {
  return XmlReader(text).document();
}

const Element* find_by_id(const Element& e, const std::string& id) {
  const auto found = e.attributes.find("id");
  if (found != e.attributes.end() && found->second == id) return &e;
  for (const auto& child : e.children) {
    if (const Element* hit = find_by_id(*child, id)) return hit;
  }
  return nullptr;
}

void collect(const Element& e, const std::string& name, std::vector<const Element*>& out) {
  if (e.name == name) out.push_back(&e);
  for (const auto& child : e.children) collect(*child, name, out);
}

std::vector<const Element*> all_named(const Element& e, const std::string& name) {
  std::vector<const Element*> out;
  collect(e, name, out);
  return out;
}

const Element& view(const Element& root, const std::string& id) {
  const Element* v = find_by_id(root, id);
  if (v == nullptr) throw std::runtime_error("no element with id " + id);
  return *v;
}

double number(const std::string& text) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (end == text.c_str()) throw std::runtime_error("not a number: " + text);
  return value;
}

std::vector<std::array<double, 2>> polygon_points(const Element& polygon) {
  std::vector<std::array<double, 2>> points;
  const std::string& text = polygon.attributes.at("points");
  for (size_t at = 0; at < text.size();) {
    const size_t comma = text.find(',', at);
    size_t space = text.find(' ', comma);
    if (space == std::string::npos) space = text.size();
    points.push_back(
        {number(text.substr(at, comma - at)), number(text.substr(comma + 1, space - comma - 1))});
    at = space + 1;
  }
  return points;
}

// px per mm read off the drawing itself: the bar's length over its label ("2 mm").
double scale_px_per_mm(const Element& root) {
  const Element& bar_group = view(root, "scale-bar");
  for (const Element* line : all_named(bar_group, "line")) {
    const auto cls = line->attributes.find("class");
    if (cls == line->attributes.end() || cls->second != "bar") continue;
    const double length_px =
        std::abs(number(line->attributes.at("x2")) - number(line->attributes.at("x1")));
    const auto texts = all_named(bar_group, "text");
    if (texts.size() != 1) throw std::runtime_error("scale bar needs one label");
    return length_px / number(texts[0]->text);
  }
  throw std::runtime_error("no scale bar line");
}

int facets_facing(const Stone& stone, const StoneGeometry& g, const Eigen::Vector3d& toward,
                  double threshold) {
  int count = 0;
  for (size_t i = 0; i < stone.facets.size(); ++i) {
    if (!g.facet_polygons[i].empty() && stone.facets[i].normal_in_stone.dot(toward) > threshold)
      ++count;
  }
  return count;
}

TEST(SvgDrawingXmlReader, RejectsWhatIsNotWellFormed) {
  // The checker itself must be able to fail, or the tests below prove nothing.
  EXPECT_NO_THROW(parse_svg("<svg a=\"1\"><g/>x &amp; y</svg>"));
  EXPECT_THROW(parse_svg("<svg><g></svg>"), std::runtime_error);
  EXPECT_THROW(parse_svg("<svg></svg><svg></svg>"), std::runtime_error);
  EXPECT_THROW(parse_svg("<svg>a & b</svg>"), std::runtime_error);
  EXPECT_THROW(parse_svg("<svg>a &foo; b</svg>"), std::runtime_error);
  EXPECT_THROW(parse_svg("<svg a=1></svg>"), std::runtime_error);
  EXPECT_THROW(parse_svg("<svg a=\"<\"></svg>"), std::runtime_error);
  EXPECT_THROW(parse_svg("<svg a=\"1\" a=\"2\"></svg>"), std::runtime_error);
  EXPECT_THROW(parse_svg("<svg>"), std::runtime_error);
}

TEST(SvgDrawing, IsWellFormedSvgWithOneRoot) {
  for (const Stone& stone : {cuboctahedron(), octagonal_gem()}) {
    const std::string svg = format_svg_drawing(stone, geometry_of(stone));
    const auto root = parse_svg(svg);
    EXPECT_EQ(root->name, "svg");
    EXPECT_EQ(root->attributes.at("xmlns"), "http://www.w3.org/2000/svg");
    EXPECT_EQ(root->attributes.at("version"), "1.1");
    EXPECT_EQ(number(root->attributes.at("width")), 900.0);  // SvgOptions default
    for (const char* id : {"top-view", "side-view", "bottom-view", "scale-bar", "title"}) {
      EXPECT_NE(find_by_id(*root, id), nullptr) << id;
    }
  }
}

TEST(SvgDrawing, TitleNamesStoneAndFacetCount) {
  const Stone stone = cuboctahedron();
  const auto root = parse_svg(format_svg_drawing(stone, geometry_of(stone)));
  EXPECT_EQ(view(*root, "title").text, "cuboctahedron - 14 facets");
}

TEST(SvgDrawing, TopViewDrawsOnePolygonPerFacetFacingUp) {
  const Stone cubo = cuboctahedron();
  const StoneGeometry g_cubo = geometry_of(cubo);
  const auto root = parse_svg(format_svg_drawing(cubo, g_cubo));
  // Top square and the 4 triangles with z > 0; the 4 side squares (n_z = 0) are edge-on.
  EXPECT_EQ(facets_facing(cubo, g_cubo, Eigen::Vector3d::UnitZ(), 0.0), 5);
  EXPECT_EQ(all_named(view(*root, "top-view"), "polygon").size(), 5u);

  // Girdle facets with n_z = +1e-17 are seen edge-on too: table + 8 crown facets remain.
  const Stone gem = octagonal_gem();
  const StoneGeometry g_gem = geometry_of(gem);
  EXPECT_EQ(facets_facing(gem, g_gem, Eigen::Vector3d::UnitZ(), 0.0), 10);
  EXPECT_EQ(facets_facing(gem, g_gem, Eigen::Vector3d::UnitZ(), 1e-9), 9);
  const auto gem_root = parse_svg(format_svg_drawing(gem, g_gem));
  EXPECT_EQ(all_named(view(*gem_root, "top-view"), "polygon").size(), 9u);
}

TEST(SvgDrawing, SideAndBottomViewsDrawFacetsFacingTheirViewer) {
  for (const Stone& stone : {cuboctahedron(), octagonal_gem()}) {
    const StoneGeometry g = geometry_of(stone);
    const auto root = parse_svg(format_svg_drawing(stone, g));
    EXPECT_EQ(static_cast<int>(all_named(view(*root, "side-view"), "polygon").size()),
              facets_facing(stone, g, -Eigen::Vector3d::UnitY(), 1e-9));
    EXPECT_EQ(static_cast<int>(all_named(view(*root, "bottom-view"), "polygon").size()),
              facets_facing(stone, g, -Eigen::Vector3d::UnitZ(), 1e-9));
  }
  // Cuboctahedron from -y: the -y square and the 4 triangles with y < 0.
  const Stone cubo = cuboctahedron();
  EXPECT_EQ(facets_facing(cubo, geometry_of(cubo), -Eigen::Vector3d::UnitY(), 1e-9), 5);
}

// The orthographic projection of a planar polygon onto the xy plane has area A |n_z|; on the
// page it is scaled by (px per mm)^2, which the scale bar states independently.
TEST(SvgDrawing, TopViewPolygonAreasAreProjectedFacetAreasAtScaleBarScale) {
  const Stone stone = octagonal_gem();
  const StoneGeometry g = geometry_of(stone);
  const auto root = parse_svg(format_svg_drawing(stone, g));
  const double px_per_mm = scale_px_per_mm(*root);
  const auto polygons = all_named(view(*root, "top-view"), "polygon");
  ASSERT_EQ(polygons.size(), 9u);
  for (const Element* polygon : polygons) {
    const auto titles = all_named(*polygon, "title");
    ASSERT_EQ(titles.size(), 1u);
    const std::string name = titles[0]->text.substr(0, titles[0]->text.find(' '));
    const int i = stone.facet_index(name);
    ASSERT_GE(i, 0) << name;
    const auto points = polygon_points(*polygon);
    ASSERT_EQ(points.size(), g.facet_polygons[i].size());
    double twice_area = 0.0;
    double perimeter = 0.0;
    for (size_t k = 0; k < points.size(); ++k) {
      const auto& a = points[k];
      const auto& b = points[(k + 1) % points.size()];
      twice_area += a[0] * b[1] - b[0] * a[1];
      perimeter += std::hypot(b[0] - a[0], b[1] - a[1]);
    }
    const double expected_px2 =
        g.facet_area_mm2[i] * stone.facets[i].normal_in_stone.z() * px_per_mm * px_per_mm;
    // Coordinates are printed to 0.01 px: each corner moves at most 0.005*sqrt(2) px, which
    // changes the area by at most perimeter * 0.0071; the bar's length (~200 px, also to
    // 0.01 px) carries a relative error below 1e-4 into px_per_mm, 2e-4 into an area.
    EXPECT_NEAR(0.5 * std::abs(twice_area), expected_px2, perimeter * 0.0071 + 2e-4 * expected_px2)
        << name;
  }
}

TEST(SvgDrawing, TopViewSilhouetteIsTheCuboctahedronSquare) {
  // Seen from above the cuboctahedron covers the square |x|, |y| <= 1 (corners (+-1, +-1, 0));
  // the projected (+-1, 0, +-1) lie on its sides, so the outline has 4 corners, 2 mm apart.
  const Stone stone = cuboctahedron();
  const auto root = parse_svg(format_svg_drawing(stone, geometry_of(stone)));
  const double px_per_mm = scale_px_per_mm(*root);
  const auto paths = all_named(view(*root, "top-view"), "path");
  ASSERT_EQ(paths.size(), 1u);
  const std::string& d = paths[0]->attributes.at("d");
  std::vector<double> xs;
  std::vector<double> ys;
  for (size_t at = 0; at < d.size(); ++at) {
    if (d[at] != 'M' && d[at] != 'L') continue;
    const size_t comma = d.find(',', at);
    xs.push_back(number(d.substr(at + 1, comma - at - 1)));
    ys.push_back(number(d.substr(comma + 1)));
  }
  ASSERT_EQ(xs.size(), 4u) << d;
  const double side_x =
      *std::max_element(xs.begin(), xs.end()) - *std::min_element(xs.begin(), xs.end());
  const double side_y =
      *std::max_element(ys.begin(), ys.end()) - *std::min_element(ys.begin(), ys.end());
  EXPECT_NEAR(side_x, 2.0 * px_per_mm, 0.02 + 2e-4 * side_x);
  EXPECT_NEAR(side_y, 2.0 * px_per_mm, 0.02 + 2e-4 * side_y);
}

TEST(SvgDrawing, SideViewDashesEdgesBetweenTwoFacetsFacingAway) {
  for (const Stone& stone : {cuboctahedron(), octagonal_gem()}) {
    const StoneGeometry g = geometry_of(stone);
    int hidden = 0;  // brute force over the polyhedron's edges, viewer at -y
    for (const auto& e : g.edges) {
      hidden += stone.facets[e.facet_left].normal_in_stone.y() > 1e-9 &&
                stone.facets[e.facet_right].normal_in_stone.y() > 1e-9;
    }
    const auto root = parse_svg(format_svg_drawing(stone, g));
    int dashed = 0;
    for (const Element* line : all_named(view(*root, "side-view"), "line")) {
      dashed += line->attributes.count("stroke-dasharray") ? 1 : 0;
    }
    EXPECT_EQ(dashed, hidden) << stone.name;
    EXPECT_GT(dashed, 0);
    if (stone.name == "cuboctahedron") {
      EXPECT_EQ(dashed, 4);  // the +y square's 4 edges
    }
  }
}

TEST(SvgDrawing, LabelsNameTheDrawnFacetsOrAreLeftOut) {
  const Stone stone = octagonal_gem();
  const StoneGeometry g = geometry_of(stone);
  const auto root = parse_svg(format_svg_drawing(stone, g));
  const auto labels = all_named(view(*root, "top-view"), "text");
  ASSERT_EQ(labels.size(), 9u);
  EXPECT_EQ(labels[0]->text, "table");
  EXPECT_EQ(all_named(view(*root, "bottom-view"), "text").size(),
            static_cast<size_t>(facets_facing(stone, g, -Eigen::Vector3d::UnitZ(), 1e-9)));

  SvgOptions no_labels;
  no_labels.label_facets = false;
  const auto bare = parse_svg(format_svg_drawing(stone, g, no_labels));
  EXPECT_TRUE(all_named(view(*bare, "top-view"), "text").empty());
  EXPECT_TRUE(all_named(view(*bare, "bottom-view"), "text").empty());
  EXPECT_EQ(all_named(view(*bare, "top-view"), "polygon").size(), 9u);
}

// A brilliant drawn small: its stars and girdle facets are too small for their names. Every
// label is drawn at 70 % of the normal size or more; a facet whose name does not fit carries
// a number, and the key maps each number, once, to that facet's name.
TEST(SvgDrawing, SmallFacetsGetNumbersAndAKey) {
  const Stone stone = make_cut("round_brilliant", {}, *named_material("crown_glass"));
  const StoneGeometry g = geometry_of(stone);
  SvgOptions options;
  options.width_px = 600;
  const auto root = parse_svg(format_svg_drawing(stone, g, options));
  const double font_px = 600.0 / 90.0;
  std::map<std::string, std::string> named;  // number -> facet name, from the key
  const auto key = all_named(view(*root, "label-key"), "text");
  ASSERT_GT(key.size(), 1u);
  for (size_t k = 1; k < key.size(); ++k) {  // the first line is the key's heading
    const std::string& entry = key[k]->text;
    const size_t space = entry.find(' ');
    ASSERT_NE(space, std::string::npos) << entry;
    EXPECT_EQ(entry.substr(0, space), std::to_string(k));
    EXPECT_TRUE(named.emplace(entry.substr(0, space), entry.substr(space + 1)).second);
  }
  size_t numbers = 0, names = 0;
  for (const char* id : {"top-view", "bottom-view"}) {
    for (const Element* text : all_named(view(*root, id), "text")) {
      EXPECT_GE(std::stod(text->attributes.at("font-size")), 0.7 * font_px - 0.01) << text->text;
      if (named.count(text->text)) {
        ++numbers;
      } else {
        EXPECT_GE(stone.facet_index(text->text), 0) << text->text;
        ++names;
      }
    }
  }
  EXPECT_EQ(numbers, named.size());
  EXPECT_GT(names, 0u);  // the table and the bezels keep their names
  for (const auto& [number, name] : named) EXPECT_GE(stone.facet_index(name), 0) << name;
}

TEST(SvgDrawing, EscapesSpecialCharactersInNames) {
  Stone stone = cuboctahedron();
  stone.name = "A & B <C> \"q\" 'a'";
  stone.facets[4].name = "t&<1";  // the +z square: drawn and labelled in the top view
  const StoneGeometry g = geometry_of(stone);
  const std::string svg = format_svg_drawing(stone, g);
  EXPECT_EQ(svg.find("<C>"), std::string::npos);
  EXPECT_EQ(svg.find("t&<1"), std::string::npos);
  EXPECT_NE(svg.find("A &amp; B &lt;C&gt; &quot;q&quot; &apos;a&apos;"), std::string::npos);
  const auto root = parse_svg(svg);
  EXPECT_EQ(view(*root, "title").text, stone.name + " - 14 facets");
  bool labelled = false;
  for (const Element* text : all_named(view(*root, "top-view"), "text"))
    labelled |= text->text == "t&<1";
  EXPECT_TRUE(labelled);
}

TEST(SvgDrawing, InvalidUtf8AndControlCharactersBecomeReplacementCharacters) {
  Stone stone = cuboctahedron();
  const std::string replacement = "\xEF\xBF\xBD";
  // A Latin-1 byte (as from an old .asc), a control character, a UTF-16 surrogate encoded
  // as UTF-8, an overlong '/', a truncated sequence at the end; valid "Å" and "€" stay.
  stone.name = std::string("Bad\xC5 x\x01y \xED\xA0\x80 \xC0\xAF \xC3\xA5\xE2\x82\xAC \xE2\x82");
  const std::string svg = format_svg_drawing(stone, geometry_of(stone));
  const auto root = parse_svg(svg);
  EXPECT_EQ(view(*root, "title").text, "Bad" + replacement + " x" + replacement + "y " +
                                           replacement + replacement + replacement + " " +
                                           replacement + replacement + " \xC3\xA5\xE2\x82\xAC " +
                                           replacement + replacement + " - 14 facets");
}

TEST(SvgDrawing, WidthOptionSetsTheDrawingWidthAndIsChecked) {
  const Stone stone = cuboctahedron();
  const StoneGeometry g = geometry_of(stone);
  SvgOptions options;
  options.width_px = 100;  // the smallest accepted
  const auto root = parse_svg(format_svg_drawing(stone, g, options));
  EXPECT_EQ(number(root->attributes.at("width")), 100.0);
  for (double bad : {99.0, 0.0, -900.0, 1e6, std::nan(""), HUGE_VAL}) {
    options.width_px = bad;
    EXPECT_THROW(format_svg_drawing(stone, g, options), InputError) << bad;
  }
}

TEST(SvgDrawing, RejectsGeometryOfAnotherStone) {
  EXPECT_THROW(format_svg_drawing(cuboctahedron(), geometry_of(octagonal_gem())),
               std::invalid_argument);
}

}  // namespace
}  // namespace facetlab::forward
