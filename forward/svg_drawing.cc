#include "forward/svg_drawing.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "forward/mesh_export.h"
#include "util/error.h"
#include "util/markup_text.h"

namespace facetlab::forward {
namespace {

// A facet whose normal is this close to perpendicular to the line of sight is seen edge-on:
// it projects to a line on the silhouette, so drawing or labelling it would only add clutter.
constexpr double kFacingCosine = 1e-9;

using Point2 = std::array<double, 2>;

// An orthographic view: screen right and up as stone-frame directions, right x up = toward.
struct View {
  const char* id;
  const char* caption;
  Eigen::Vector3d toward_viewer;
  Eigen::Vector3d right;
  Eigen::Vector3d up;
  bool dash_hidden_edges;
  bool labelled;
};

const std::array<View, 3>& views() {
  static const std::array<View, 3> all = {{
      {"top-view", "top (crown)", Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
       Eigen::Vector3d::UnitY(), false, true},
      {"side-view", "side (looking along +y)", -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(),
       Eigen::Vector3d::UnitZ(), true, false},
      {"bottom-view", "bottom (pavilion)", -Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitX(),
       Eigen::Vector3d::UnitY(), false, true},
  }};
  return all;
}

bool faces_viewer(const Facet& facet, const View& view) {
  return facet.normal_in_stone.dot(view.toward_viewer) > kFacingCosine;
}

bool faces_away(const Facet& facet, const View& view) {
  return facet.normal_in_stone.dot(view.toward_viewer) < -kFacingCosine;
}

Point2 project(const Eigen::Vector3d& v, const View& view) {
  return {v.dot(view.right), v.dot(view.up)};
}

std::string px(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", value);
  return text;
}

// The largest 1, 2 or 5 times a power of ten not above `limit_mm` (> 0).
double nice_length_mm(double limit_mm) {
  const double decade = std::pow(10.0, std::floor(std::log10(limit_mm)));
  for (double step : {5.0, 2.0, 1.0}) {
    if (step * decade <= limit_mm) return step * decade;
  }
  return decade;
}

// Andrew's monotone chain; the projection of a convex solid is the hull of its vertices.
std::vector<Point2> convex_hull(std::vector<Point2> points) {
  std::sort(points.begin(), points.end());
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  const auto turn = [](const Point2& o, const Point2& a, const Point2& b) {
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
  };
  std::vector<Point2> hull(2 * points.size());
  size_t k = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    while (k >= 2 && turn(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && turn(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

// Area centroid of a simple polygon; the vertex mean when it is too thin to have one.
Point2 centroid(const std::vector<Point2>& polygon) {
  double twice_area = 0.0;
  Point2 sum = {0.0, 0.0};
  Point2 mean = {0.0, 0.0};
  for (size_t k = 0; k < polygon.size(); ++k) {
    const Point2& a = polygon[k];
    const Point2& b = polygon[(k + 1) % polygon.size()];
    const double cross = a[0] * b[1] - b[0] * a[1];
    twice_area += cross;
    sum[0] += (a[0] + b[0]) * cross;
    sum[1] += (a[1] + b[1]) * cross;
    mean[0] += a[0] / static_cast<double>(polygon.size());
    mean[1] += a[1] / static_cast<double>(polygon.size());
  }
  if (std::abs(twice_area) < 1e-12) return mean;
  return {sum[0] / (3.0 * twice_area), sum[1] / (3.0 * twice_area)};
}

struct Extent {
  Point2 low = {INFINITY, INFINITY};
  Point2 high = {-INFINITY, -INFINITY};
  double width() const { return high[0] - low[0]; }
  double height() const { return high[1] - low[1]; }
};

Extent view_extent(const StoneGeometry& geometry, const View& view) {
  Extent e;
  for (const auto& v : geometry.vertices_in_stone) {
    const Point2 p = project(v, view);
    for (int k = 0; k < 2; ++k) {
      e.low[k] = std::min(e.low[k], p[k]);
      e.high[k] = std::max(e.high[k], p[k]);
    }
  }
  return e;
}

// Places stone-frame view coordinates (mm, up positive) on the page (px, down positive).
struct Placement {
  double px_per_mm = 1.0;
  Point2 view_center_mm = {0.0, 0.0};
  Point2 page_center_px = {0.0, 0.0};
  Point2 to_page(const Point2& p) const {
    return {page_center_px[0] + px_per_mm * (p[0] - view_center_mm[0]),
            page_center_px[1] - px_per_mm * (p[1] - view_center_mm[1])};
  }
};

std::string points_attribute(const std::vector<Point2>& page) {
  std::string out;
  for (const Point2& p : page) out += (out.empty() ? "" : " ") + px(p[0]) + "," + px(p[1]);
  return out;
}

std::string line_element(const Point2& a, const Point2& b, const std::string& style) {
  return "<line x1=\"" + px(a[0]) + "\" y1=\"" + px(a[1]) + "\" x2=\"" + px(b[0]) + "\" y2=\"" +
         px(b[1]) + "\" " + style + "/>\n";
}

std::string text_element(const Point2& at, double font_px, const std::string& extra,
                         const std::string& text) {
  return "<text x=\"" + px(at[0]) + "\" y=\"" + px(at[1]) + "\" font-size=\"" + px(font_px) +
         "\" " + extra + ">" + markup_escaped(text, Markup::kXml) + "</text>\n";
}

std::string facet_polygons_svg(const Stone& stone, const StoneGeometry& geometry, const View& view,
                               const Placement& placement) {
  std::string out =
      "<g class=\"facets\" fill=\"#e6eef7\" stroke=\"#1d2b3a\" stroke-width=\"1\" "
      "stroke-linejoin=\"round\">\n";
  for (size_t i = 0; i < stone.facets.size(); ++i) {
    const auto& polygon = geometry.facet_polygons[i];
    if (polygon.empty() || !faces_viewer(stone.facets[i], view)) continue;
    std::vector<Point2> page;
    for (int v : polygon)
      page.push_back(placement.to_page(project(geometry.vertices_in_stone[v], view)));
    out += "<polygon points=\"" + points_attribute(page) + "\"><title>" +
           markup_escaped(stone.facets[i].name + " (" + stone.facets[i].group + ")", Markup::kXml) +
           "</title></polygon>\n";
  }
  return out + "</g>\n";
}

std::string silhouette_svg(const StoneGeometry& geometry, const View& view,
                           const Placement& placement) {
  std::vector<Point2> projected;
  for (const auto& v : geometry.vertices_in_stone) projected.push_back(project(v, view));
  std::string d;
  for (const Point2& p : convex_hull(projected)) {
    const Point2 page = placement.to_page(p);
    d += (d.empty() ? "M" : " L") + px(page[0]) + "," + px(page[1]);
  }
  return "<path class=\"silhouette\" d=\"" + d +
         " Z\" fill=\"none\" stroke=\"#0b1620\" stroke-width=\"2\" stroke-linejoin=\"round\"/>\n";
}

// An edge is hidden when both its facets face away; edges of edge-on facets lie on the
// silhouette, which is drawn solid.
std::string hidden_edges_svg(const Stone& stone, const StoneGeometry& geometry, const View& view,
                             const Placement& placement) {
  const int facet_count = static_cast<int>(stone.facets.size());
  const int vertex_count = static_cast<int>(geometry.vertices_in_stone.size());
  std::string out = "<g class=\"hidden-edges\">\n";
  for (const PolyhedronEdge& e : geometry.edges) {
    const bool known = e.facet_left >= 0 && e.facet_left < facet_count && e.facet_right >= 0 &&
                       e.facet_right < facet_count && e.vertex_a >= 0 &&
                       e.vertex_a < vertex_count && e.vertex_b >= 0 && e.vertex_b < vertex_count;
    if (!known || !faces_away(stone.facets[e.facet_left], view) ||
        !faces_away(stone.facets[e.facet_right], view)) {
      continue;
    }
    out += line_element(placement.to_page(project(geometry.vertices_in_stone[e.vertex_a], view)),
                        placement.to_page(project(geometry.vertices_in_stone[e.vertex_b], view)),
                        "stroke=\"#6b7b8c\" stroke-width=\"0.8\" stroke-dasharray=\"4,3\"");
  }
  return out + "</g>\n";
}

// A name shrunk below this fraction of the normal font size is hard to read: the facet gets a
// number instead, and the drawing a key from numbers to names.
constexpr double kReadableFraction = 0.7;

// The font size at which a label fits its polygon's box (sans-serif runs about 0.6 em per
// character), at most the normal size.
double label_fit_px(const std::vector<Point2>& page, size_t characters, double font_px) {
  Point2 low = page.front();
  Point2 high = page.front();
  for (const Point2& p : page) {
    for (int k = 0; k < 2; ++k) {
      low[k] = std::min(low[k], p[k]);
      high[k] = std::max(high[k], p[k]);
    }
  }
  const double fit_width =
      0.9 * (high[0] - low[0]) / (0.6 * static_cast<double>(std::max<size_t>(characters, 1)));
  const double fit_height = 0.8 * (high[1] - low[1]);
  return std::min({font_px, fit_width, fit_height});
}

// Labels of the facets facing the view: the name where it fits at a readable size, else the
// facet's number in the key (numbers run on across views; `key` collects "N name").
std::string labels_svg(const Stone& stone, const StoneGeometry& geometry, const View& view,
                       const Placement& placement, double font_px, std::vector<std::string>& key) {
  std::string out =
      "<g class=\"labels\" font-family=\"sans-serif\" fill=\"#102030\" "
      "text-anchor=\"middle\">\n";
  for (size_t i = 0; i < stone.facets.size(); ++i) {
    const auto& polygon = geometry.facet_polygons[i];
    if (polygon.empty() || !faces_viewer(stone.facets[i], view)) continue;
    std::vector<Point2> page;
    for (int v : polygon) {
      page.push_back(placement.to_page(project(geometry.vertices_in_stone[v], view)));
    }
    const std::string& name = stone.facets[i].name;
    const double fit_px = label_fit_px(page, name.size(), font_px);
    if (fit_px >= kReadableFraction * font_px) {
      out += text_element(centroid(page), fit_px, "dy=\"0.35em\"", name);
      continue;
    }
    key.push_back(std::to_string(key.size() + 1) + " " + name);
    // A white halo keeps the number readable over the facet edges it overlaps.
    out += text_element(centroid(page), kReadableFraction * font_px,
                        "dy=\"0.35em\" class=\"key-number\" stroke=\"#ffffff\" "
                        "stroke-width=\"2\" paint-order=\"stroke\"",
                        std::to_string(key.size()));
  }
  return out + "</g>\n";
}

// The key of numbered labels in columns, top-left at `origin_px`; its height in *height_px.
std::string key_svg(const std::vector<std::string>& key, const Point2& origin_px, double width_px,
                    double font_px, double* height_px) {
  *height_px = 0.0;
  if (key.empty()) return "";
  size_t longest = 0;
  for (const std::string& entry : key) longest = std::max(longest, entry.size());
  const double column_px = (static_cast<double>(longest) + 3.0) * 0.6 * font_px;
  const size_t columns = std::max<size_t>(1, static_cast<size_t>(width_px / column_px));
  const size_t rows = (key.size() + columns - 1) / columns;
  const double row_px = 1.3 * font_px;
  std::string out = "<g id=\"label-key\" font-family=\"sans-serif\" fill=\"#102030\">\n";
  out += text_element({origin_px[0], origin_px[1]}, font_px, "font-weight=\"bold\"",
                      "Facets numbered in the views:");
  for (size_t k = 0; k < key.size(); ++k) {
    const Point2 at = {origin_px[0] + static_cast<double>(k / rows) * column_px,
                       origin_px[1] + static_cast<double>(k % rows + 1) * row_px};
    out += text_element(at, font_px, "", key[k]);
  }
  *height_px = static_cast<double>(rows + 1) * row_px;
  return out + "</g>\n";
}

std::string scale_bar_svg(const Point2& left_px, double px_per_mm, double limit_mm,
                          double font_px) {
  const double length_mm = nice_length_mm(limit_mm);
  const Point2 right_px = {left_px[0] + length_mm * px_per_mm, left_px[1]};
  const double tick = 0.6 * font_px;
  char label[48];
  std::snprintf(label, sizeof label, "%g mm", length_mm);
  std::string out = "<g id=\"scale-bar\" stroke=\"#0b1620\" stroke-width=\"1.5\">\n";
  out += "<line class=\"bar\" x1=\"" + px(left_px[0]) + "\" y1=\"" + px(left_px[1]) + "\" x2=\"" +
         px(right_px[0]) + "\" y2=\"" + px(right_px[1]) + "\"/>\n";
  for (const Point2& end : {left_px, right_px}) {
    out += line_element({end[0], end[1] - tick}, {end[0], end[1] + tick}, "");
  }
  out += text_element({right_px[0] + font_px, left_px[1]}, font_px,
                      "dy=\"0.35em\" stroke=\"none\" font-family=\"sans-serif\"", label);
  return out + "</g>\n";
}

int redundant_count(const StoneGeometry& geometry) {
  return static_cast<int>(std::count_if(geometry.facet_polygons.begin(),
                                        geometry.facet_polygons.end(),
                                        [](const auto& p) { return p.empty(); }));
}

std::string title_text(const Stone& stone, const StoneGeometry& geometry) {
  std::string title = (stone.name.empty() ? std::string("(unnamed stone)") : stone.name) + " - " +
                      std::to_string(stone.facets.size()) + " facets";
  const int redundant = redundant_count(geometry);
  if (redundant > 0) title += " (" + std::to_string(redundant) + " redundant)";
  return title;
}

void check_width(double width_px) {
  if (!(width_px >= 100.0 && width_px <= 100000.0)) {
    throw InputError(located("svg drawing", "width_px",
                             "must be a number from 100 to 100000, got " + px(width_px)));
  }
}

}  // namespace

std::string format_svg_drawing(const Stone& stone, const StoneGeometry& geometry,
                               const SvgOptions& options) {
  check_export_geometry(stone, geometry);
  check_width(options.width_px);
  if (geometry.vertices_in_stone.empty()) {
    throw std::invalid_argument("svg drawing: geometry has no vertices");
  }
  const double width = options.width_px;
  const double margin = 0.03 * width;
  const double gap = 0.04 * width;
  const double font_px = std::max(6.0, width / 90.0);
  const double title_px = 1.8 * font_px;
  const double panel_width = (width - 2.0 * margin - 2.0 * gap) / 3.0;
  const double panel_height_limit = 1.5 * panel_width;  // keeps a needle of a stone on the page

  std::array<Extent, 3> extent;
  double widest_mm = 0.0;
  double tallest_mm = 0.0;
  for (size_t k = 0; k < views().size(); ++k) {
    extent[k] = view_extent(geometry, views()[k]);
    widest_mm = std::max(widest_mm, extent[k].width());
    tallest_mm = std::max(tallest_mm, extent[k].height());
  }
  // One scale for all three panels, so that the scale bar measures every view.
  double px_per_mm = panel_width / std::max(widest_mm, 1e-300);
  if (tallest_mm * px_per_mm > panel_height_limit) px_per_mm = panel_height_limit / tallest_mm;
  if (!std::isfinite(px_per_mm) || px_per_mm <= 0.0) {
    throw std::invalid_argument("svg drawing: the stone has no extent to draw");
  }
  const double panel_height = std::max(tallest_mm * px_per_mm, 2.0 * font_px);
  const double panel_top = margin + title_px + 3.5 * font_px;
  const double scale_bar_y = panel_top + panel_height + 3.0 * font_px;
  std::string views_svg;
  std::vector<std::string> key;
  for (size_t k = 0; k < views().size(); ++k) {
    const View& view = views()[k];
    const double left = margin + static_cast<double>(k) * (panel_width + gap);
    Placement placement;
    placement.px_per_mm = px_per_mm;
    placement.view_center_mm = {0.5 * (extent[k].low[0] + extent[k].high[0]),
                                0.5 * (extent[k].low[1] + extent[k].high[1])};
    placement.page_center_px = {left + 0.5 * panel_width, panel_top + 0.5 * panel_height};
    views_svg += text_element({left + 0.5 * panel_width, panel_top - 1.0 * font_px}, 1.2 * font_px,
                              "class=\"caption\" font-family=\"sans-serif\" text-anchor=\"middle\"",
                              view.caption);
    views_svg += "<g id=\"" + std::string(view.id) + "\">\n";
    views_svg += facet_polygons_svg(stone, geometry, view, placement);
    if (view.dash_hidden_edges) views_svg += hidden_edges_svg(stone, geometry, view, placement);
    views_svg += silhouette_svg(geometry, view, placement);
    if (view.labelled && options.label_facets) {
      views_svg += labels_svg(stone, geometry, view, placement, font_px, key);
    }
    views_svg += "</g>\n";
  }
  double key_height = 0.0;
  const std::string key_text = key_svg(key, {margin, scale_bar_y + 3.0 * font_px},
                                       width - 2.0 * margin, font_px, &key_height);
  const double height = scale_bar_y + 2.0 * font_px + key_height + margin;

  std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\" standalone=\"no\"?>\n";
  out += "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" + px(width) +
         "\" height=\"" + px(height) + "\" viewBox=\"0 0 " + px(width) + " " + px(height) + "\">\n";
  out += "<title>" + markup_escaped(title_text(stone, geometry), Markup::kXml) + "</title>\n";
  out += "<rect x=\"0\" y=\"0\" width=\"" + px(width) + "\" height=\"" + px(height) +
         "\" fill=\"#ffffff\"/>\n";
  out += text_element({margin, margin + title_px}, title_px,
                      "id=\"title\" font-family=\"sans-serif\" font-weight=\"bold\"",
                      title_text(stone, geometry));
  out += views_svg;
  out += scale_bar_svg({margin, scale_bar_y}, px_per_mm, 0.8 * panel_width / px_per_mm, font_px);
  out += key_text;
  out += "</svg>\n";
  return out;
}

}  // namespace facetlab::forward
