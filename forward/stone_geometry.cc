#include "forward/stone_geometry.h"

#include <CGAL/Convex_hull_3/dual/Convex_hull_traits_dual_3.h>
#include <CGAL/Convex_hull_3/dual/halfspace_intersection_interior_point_3.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/HalfedgeDS_default.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>
#include <CGAL/intersections.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <stdexcept>

#include "util/error.h"

namespace facetlab::forward {
namespace {

using Exact = CGAL::Exact_predicates_exact_constructions_kernel;
using Inexact = CGAL::Exact_predicates_inexact_constructions_kernel;

void check_facet_values(const std::vector<Facet>& facets, const std::string& source) {
  if (facets.size() < 4) {
    throw InputError(located(
        source, "facets", "a solid needs at least 4 facets, got " + std::to_string(facets.size())));
  }
  for (size_t i = 0; i < facets.size(); ++i) {
    const Facet& f = facets[i];
    const std::string place = "facet '" + f.name + "' (#" + std::to_string(i) + ")";
    if (!f.normal_in_stone.allFinite() || !std::isfinite(f.distance_mm)) {
      throw InputError(located(source, place, "normal and distance must be finite numbers"));
    }
    if (std::abs(f.normal_in_stone.norm() - 1.0) > 1e-9) {
      throw InputError(located(source, place, "normal is not of unit length"));
    }
    if (std::abs(f.distance_mm) > 1e6) {
      throw InputError(located(source, place, "distance beyond 1 km: not a stone in mm"));
    }
  }
}

// The facets bound a solid only if their normals leave no direction free: the origin must
// lie strictly inside the convex hull of the normals (else a ray escapes along that way).
void check_bounded(const std::vector<Facet>& facets, const std::string& source) {
  std::vector<Inexact::Point_3> tips;
  for (const Facet& f : facets) {
    tips.emplace_back(f.normal_in_stone.x(), f.normal_in_stone.y(), f.normal_in_stone.z());
  }
  const std::string problem =
      "the facets do not enclose a bounded solid (some direction has no facet facing it)";
  const Inexact::Point_3 origin(0, 0, 0);
  CGAL::Surface_mesh<Inexact::Point_3> hull;
  if (CGAL::coplanar(tips[0], tips[1], tips[2], tips[3]) &&
      std::all_of(tips.begin(), tips.end(),
                  [&](const auto& p) { return CGAL::coplanar(tips[0], tips[1], tips[2], p); })) {
    throw InputError(located(source, "facets", problem));
  }
  CGAL::convex_hull_3(tips.begin(), tips.end(), hull);
  if (hull.number_of_faces() < 4) throw InputError(located(source, "facets", problem));
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (auto v : hull.vertices()) {
    const auto& p = hull.point(v);
    mean += Eigen::Vector3d(p.x(), p.y(), p.z());
  }
  mean /= static_cast<double>(hull.number_of_vertices());
  const Inexact::Point_3 inside(mean.x(), mean.y(), mean.z());
  for (auto f : hull.faces()) {
    std::vector<Inexact::Point_3> corner;
    for (auto v : CGAL::vertices_around_face(hull.halfedge(f), hull))
      corner.push_back(hull.point(v));
    const auto side_origin = CGAL::orientation(corner[0], corner[1], corner[2], origin);
    const auto side_inside = CGAL::orientation(corner[0], corner[1], corner[2], inside);
    if (side_origin == CGAL::COPLANAR || side_origin != side_inside) {
      throw InputError(located(source, "facets", problem));
    }
  }
}

Exact::Plane_3 exact_plane(const Facet& f) {
  // normal . x - distance <= 0 is CGAL's lower halfspace a x + b y + c z + d <= 0.
  return Exact::Plane_3(f.normal_in_stone.x(), f.normal_in_stone.y(), f.normal_in_stone.z(),
                        -f.distance_mm);
}

Exact::Point_3 interior_point(const std::vector<Exact::Plane_3>& planes,
                              const std::string& source) {
  const Exact::Point_3 origin(0, 0, 0);
  if (std::all_of(planes.begin(), planes.end(),
                  [&](const auto& h) { return h.has_on_negative_side(origin); })) {
    return origin;
  }
  const auto found = CGAL::halfspace_intersection_interior_point_3(planes.begin(), planes.end());
  // Rounded to double: the dual hull runs on the inexact kernel (exact_corners).
  const Exact::Point_3 rounded =
      found ? Exact::Point_3(CGAL::to_double(found->x()), CGAL::to_double(found->y()),
                             CGAL::to_double(found->z()))
            : origin;
  if (!found || !std::all_of(planes.begin(), planes.end(),
                             [&](const auto& h) { return h.has_on_negative_side(rounded); })) {
    throw InputError(
        located(source, "facets", "the facets enclose no volume (empty or flat intersection)"));
  }
  return rounded;
}

// The solid's corners in exact lexicographic order, rounded to double, and per facet the
// corners on its plane (ascending; empty for a facet equal to an earlier one).
struct SolidCorners {
  std::vector<Eigen::Vector3d> rounded;
  std::vector<std::vector<int>> on_plane;
};

// Where three planes meet, as CGAL's build_primal_polyhedron constructs it: the planes
// shifted to the interior point `origin`, met, shifted back. nullopt when they do not meet
// in one point.
std::optional<Exact::Point_3> meeting_point(const std::vector<Exact::Plane_3>& planes,
                                            const std::array<int, 3>& three,
                                            const Exact::Point_3& origin) {
  std::array<Exact::Plane_3, 3> shifted;
  for (int k = 0; k < 3; ++k) {
    const Exact::Plane_3& p = planes[three[k]];
    const Exact::FT d = p.d() + origin.x() * p.a() + origin.y() * p.b() + origin.z() * p.c();
    shifted[k] = Exact::Plane_3(p.a(), p.b(), p.c(), d);
  }
  const auto met = CGAL::intersection(shifted[0], shifted[1], shifted[2]);
  const Exact::Point_3* point = met ? boost::get<Exact::Point_3>(&*met) : nullptr;
  if (point == nullptr) return std::nullopt;
  return Exact::Point_3(origin.x() + point->x(), origin.y() + point->y(), origin.z() + point->z());
}

// A freshly constructed point rounded to double, the same in every call: the middle of
// its interval approximation where that is within kRoundedRelative of its size (1 mm at
// least), else from its exact value. CGAL's own to_double would not do: it takes the
// middle of an interval as wide as 1e-5 of the value (a corner on a nearly parallel pair
// of planes ended 2e-7 mm off), and the interval a number has depends on its history, since
// it tightens once anything has computed the exact value (below, rounded_corner).
constexpr double kRoundedRelative = 1e-11;

double rounded(const Exact::FT& fresh) {
  const std::pair<double, double> interval = CGAL::to_interval(fresh);
  const double middle = 0.5 * (interval.first + interval.second);
  if (interval.second - interval.first <= kRoundedRelative * std::max(1.0, std::abs(middle)))
    return middle;
  return CGAL::to_double(CGAL::exact(fresh));
}

Eigen::Vector3d rounded(const Exact::Point_3& fresh) {
  return {rounded(fresh.x()), rounded(fresh.y()), rounded(fresh.z())};
}

// A corner rounded to double, the same in every call. A corner's lazy number had its exact
// value computed when the corner map's comparisons needed it, and their order follows the
// dual hull's face order, which follows the heap; of several planes meeting in one corner
// the hull picks triples in that order too. Rounded from a fresh construction from its
// lowest-numbered triple of planes that meet in one point, a corner rounds alike whatever
// ran before (forcing every corner exact would do it too, at ten times the cost of the
// whole geometry). Before, the same stone gave corners an ulp apart from one call to the
// next, and fits that differed in their sixth digit (docs/reconstruction.md,
// "Reproducible").
Eigen::Vector3d rounded_corner(const std::vector<Exact::Plane_3>& planes,
                               const std::set<int>& facets_through, const Exact::Point_3& origin) {
  const std::vector<int> f(facets_through.begin(), facets_through.end());
  for (std::size_t a = 0; a < f.size(); ++a)
    for (std::size_t b = a + 1; b < f.size(); ++b)
      for (std::size_t c = b + 1; c < f.size(); ++c)
        if (const auto p = meeting_point(planes, {f[a], f[b], f[c]}, origin)) return rounded(*p);
  throw std::logic_error("compute_geometry: no three planes of a corner meet in it");
}

// CGAL's halfspace_intersection_3, with the incidences it knows but does not return: the
// solid is the dual of the convex hull of the planes seen as points about an interior
// point, each hull face a corner (where its three planes meet) and each hull vertex a
// facet. Testing every facet against every corner exactly instead (Plane_3::has_on) cost
// three quarters of a brilliant's geometry, since every true incidence is an exact zero
// the interval filter cannot decide. The hull runs on the inexact kernel: its dual traits
// only evaluate exact predicates of the input planes (no constructions), so it is the same
// hull; the corners are constructed exactly as CGAL does.
// Coincident corners (planes meeting in one point by design: the dual hull triangulates
// them) share one exact point and pool their facets.
SolidCorners exact_corners(const std::vector<Facet>& facets,
                           const std::vector<Exact::Plane_3>& planes,
                           const std::vector<int>& first_equal, const Exact::Point_3& inside) {
  using DualTraits = CGAL::Convex_hull_3::Convex_hull_traits_dual_3<Inexact>;
  using DualHull = CGAL::HalfedgeDS_default<DualTraits, CGAL::HalfedgeDS_items_3>;
  // inside has double coordinates (interior_point), so both kernels hold it exactly.
  const Inexact::Point_3 inside_inexact(CGAL::to_double(inside.x()), CGAL::to_double(inside.y()),
                                        CGAL::to_double(inside.z()));
  const Exact::Point_3& origin = inside;
  std::vector<Inexact::Plane_3> inexact_planes;
  std::map<std::array<double, 4>, int> index_of_plane;  // first facet with these coefficients
  for (std::size_t i = 0; i < facets.size(); ++i) {
    const Facet& f = facets[i];
    const std::array<double, 4> abcd = {f.normal_in_stone.x(), f.normal_in_stone.y(),
                                        f.normal_in_stone.z(), -f.distance_mm};
    inexact_planes.emplace_back(abcd[0], abcd[1], abcd[2], abcd[3]);
    index_of_plane.emplace(abcd, static_cast<int>(i));
  }
  DualHull dual;
  CGAL::convex_hull_3(inexact_planes.begin(), inexact_planes.end(), dual,
                      DualTraits(inside_inexact));
  const auto facet_of = [&](const Inexact::Plane_3& p) {
    return index_of_plane.at({p.a(), p.b(), p.c(), p.d()});
  };

  struct Corner {
    std::set<int> facets;           // every facet through it (first of equal planes)
    Eigen::Vector3d rounded_alone;  // of the first triple met, fresh
  };
  std::map<Exact::Point_3, Corner> corner_at;  // Point_3 < is exact lexicographic order
  for (auto face : faces(dual)) {
    const auto h = face->halfedge();
    std::array<int, 3> corner_facets = {facet_of(h->vertex()->point()),
                                        facet_of(h->next()->vertex()->point()),
                                        facet_of(h->next()->next()->vertex()->point())};
    std::sort(corner_facets.begin(), corner_facets.end());
    const std::optional<Exact::Point_3> corner = meeting_point(planes, corner_facets, origin);
    if (!corner) throw std::logic_error("compute_geometry: a hull face is not a corner");
    // Rounded now, before the map compares it: what three planes alone give.
    const Eigen::Vector3d alone = rounded(*corner);
    const auto [it, inserted] = corner_at.try_emplace(*corner);
    if (inserted) it->second.rounded_alone = alone;
    for (int f : corner_facets) it->second.facets.insert(first_equal[f]);
  }

  SolidCorners corners;
  corners.on_plane.resize(facets.size());
  for (const auto& [exact_point, at] : corner_at) {
    for (int f : at.facets) corners.on_plane[f].push_back(static_cast<int>(corners.rounded.size()));
    // Three facets: the one triple, rounded fresh above. More: the hull's triple depends
    // on its face order, so the lowest one is met again.
    corners.rounded.push_back(at.facets.size() == 3 ? at.rounded_alone
                                                    : rounded_corner(planes, at.facets, origin));
  }
  return corners;
}

// Orders the vertices on one facet counter-clockwise seen from outside (along +normal).
std::vector<int> ordered_polygon(std::vector<int> on_plane, const Eigen::Vector3d& normal,
                                 const std::vector<Eigen::Vector3d>& vertices) {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  for (int v : on_plane) center += vertices[v];
  center /= static_cast<double>(on_plane.size());
  const Eigen::Vector3d u = normal.unitOrthogonal();
  const Eigen::Vector3d w = normal.cross(u);
  std::vector<double> angle(vertices.size(), 0.0);
  for (int v : on_plane) {
    const Eigen::Vector3d d = vertices[v] - center;
    angle[v] = std::atan2(d.dot(w), d.dot(u));
  }
  std::sort(on_plane.begin(), on_plane.end(), [&](int a, int b) { return angle[a] < angle[b]; });
  return on_plane;
}

// Planes that meet in one corner by design (girdle and table corners of a brilliant) are
// rarely concurrent in double precision, so the exact solid has clusters of vertices a few
// 1e-16 mm apart joined by edges nobody cut. Vertices closer than kMergeRelative x the
// stone's size are merged (contracting those edges keeps V - E + F = 2); a facet whose
// outline merges into a segment or point is then listed as tiny. Returns, per vertex, the
// index of its merged vertex (numbered in order of first appearance); each merged vertex is
// placed at its cluster's first member.
constexpr double kMergeRelative = 1e-9;

std::vector<int> merge_close_vertices(const std::vector<Eigen::Vector3d>& vertices) {
  Eigen::Vector3d low = vertices.front(), high = vertices.front();
  for (const auto& v : vertices) {
    low = low.cwiseMin(v);
    high = high.cwiseMax(v);
  }
  const double tolerance = kMergeRelative * (high - low).norm();
  std::vector<int> root(vertices.size());
  std::iota(root.begin(), root.end(), 0);
  const auto find = [&](int v) {
    while (root[v] != v) v = root[v] = root[root[v]];
    return v;
  };
  for (size_t a = 0; a < vertices.size(); ++a) {
    for (size_t b = a + 1; b < vertices.size(); ++b) {
      if ((vertices[a] - vertices[b]).norm() <= tolerance) {
        const int ra = find(static_cast<int>(a)), rb = find(static_cast<int>(b));
        root[std::max(ra, rb)] = std::min(ra, rb);
      }
    }
  }
  std::vector<int> merged(vertices.size(), -1);
  std::vector<int> number_of_root(vertices.size(), -1);
  int next = 0;
  for (size_t v = 0; v < vertices.size(); ++v) {
    const int r = find(static_cast<int>(v));
    if (number_of_root[r] < 0) number_of_root[r] = next++;
    merged[v] = number_of_root[r];
  }
  return merged;
}

double polygon_area(const std::vector<int>& polygon, const Eigen::Vector3d& normal,
                    const std::vector<Eigen::Vector3d>& vertices) {
  Eigen::Vector3d twice_area = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < polygon.size(); ++k) {
    twice_area += vertices[polygon[k]].cross(vertices[polygon[(k + 1) % polygon.size()]]);
  }
  return 0.5 * twice_area.dot(normal);
}

}  // namespace

int StoneGeometry::euler_characteristic() const {
  const int faces = static_cast<int>(std::count_if(facet_polygons.begin(), facet_polygons.end(),
                                                   [](const auto& p) { return !p.empty(); }));
  return static_cast<int>(vertices_in_stone.size()) - static_cast<int>(edges.size()) + faces;
}

StoneGeometry compute_geometry(const std::vector<Facet>& facets, const std::string& source,
                               const GeometryOptions& options) {
  check_facet_values(facets, source);
  check_bounded(facets, source);

  std::vector<Exact::Plane_3> planes;
  planes.reserve(facets.size());
  for (const Facet& f : facets) planes.push_back(exact_plane(f));
  const Exact::Point_3 inside = interior_point(planes, source);

  // Of equal planes, only the first bounds the solid; the others are redundant.
  std::vector<int> first_equal(facets.size());
  for (size_t i = 0; i < facets.size(); ++i) {
    first_equal[i] = static_cast<int>(i);
    for (size_t j = 0; j < i; ++j) {
      if (planes[j] == planes[i]) {
        first_equal[i] = static_cast<int>(j);
        break;
      }
    }
  }
  // The vertices are numbered in exact lexicographic order, not in the hull's: that order
  // follows the heap, and the numbering decides which member of a cluster of nearly
  // coincident corners (merge_close_vertices) places the merged vertex, so the same facets
  // gave solids that differed at 1e-16 mm, and traced stones that differed at 1e-13 px, from
  // one call to the next.
  const SolidCorners corners = exact_corners(facets, planes, first_equal, inside);
  const std::vector<Eigen::Vector3d>& rounded = corners.rounded;
  const std::vector<int> merged = merge_close_vertices(rounded);

  StoneGeometry g;
  for (size_t v = 0; v < rounded.size(); ++v) {
    if (merged[v] == static_cast<int>(g.vertices_in_stone.size()))
      g.vertices_in_stone.push_back(rounded[v]);
  }
  g.facet_polygons.resize(facets.size());
  g.facet_area_mm2.assign(facets.size(), 0.0);
  std::vector<std::string> collapsed;  // facets whose outline merged into a point or segment

  for (size_t i = 0; i < facets.size(); ++i) {
    const std::vector<int>& on_plane = corners.on_plane[i];
    if (on_plane.size() < 3) {
      g.redundant_facets.push_back(facets[i].name);
      continue;
    }
    std::vector<int> polygon;
    for (int v : ordered_polygon(on_plane, facets[i].normal_in_stone, rounded)) {
      const int m = merged[v];
      if (polygon.empty() || (polygon.back() != m && polygon.front() != m)) polygon.push_back(m);
    }
    if (polygon.size() < 3) {
      collapsed.push_back(facets[i].name);
      continue;
    }
    g.facet_polygons[i] = polygon;
    g.facet_area_mm2[i] =
        polygon_area(g.facet_polygons[i], facets[i].normal_in_stone, g.vertices_in_stone);
  }

  std::map<std::pair<int, int>, size_t> edge_of;
  for (size_t i = 0; i < facets.size(); ++i) {
    const auto& polygon = g.facet_polygons[i];
    for (size_t k = 0; k < polygon.size(); ++k) {
      const int a = polygon[k];
      const int b = polygon[(k + 1) % polygon.size()];
      const auto key = std::minmax(a, b);
      const auto found = edge_of.find(key);
      if (found == edge_of.end()) {
        edge_of.emplace(key, g.edges.size());
        g.edges.push_back({a, b, static_cast<int>(i), -1});
      } else {
        g.edges[found->second].facet_right = static_cast<int>(i);
      }
    }
  }

  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  for (const auto& v : g.vertices_in_stone) center += v;
  center /= static_cast<double>(g.vertices_in_stone.size());
  for (size_t i = 0; i < facets.size(); ++i) {
    if (g.facet_polygons[i].empty()) continue;
    g.surface_area_mm2 += g.facet_area_mm2[i];
    // Pyramid from the centre over the facet: height = distance of the plane from centre.
    const double height = facets[i].distance_mm - facets[i].normal_in_stone.dot(center);
    g.volume_mm3 += g.facet_area_mm2[i] * height / 3.0;
  }
  for (size_t i = 0; i < facets.size(); ++i) {
    const bool is_collapsed =
        std::find(collapsed.begin(), collapsed.end(), facets[i].name) != collapsed.end();
    if (is_collapsed ||
        (!g.facet_polygons[i].empty() &&
         g.facet_area_mm2[i] < options.tiny_facet_area_fraction * g.surface_area_mm2)) {
      g.tiny_facets.push_back(facets[i].name);
    }
  }
  return g;
}

}  // namespace facetlab::forward
