#include "forward/protrusions.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "forward/edge_rays.h"
#include "forward/screen_geometry.h"

namespace facetlab::forward {
namespace {

// The analytic model samples its curve coarsely (to find a total reflection and draw the
// conic), without Fresnel factors: it is meant to cost little over the trace itself.
constexpr int kAnalyticCurveSamples = 4;

EdgeEvent event_at(const ExitPath& exit, size_t step) {
  return {exit.events[step], step > 0};
}

const Facet& facet_of(const ProtrusionSetup& setup, int index) {
  return setup.stone->facets[static_cast<size_t>(index)];
}

// The beam's incoming direction at each step (in_dirs[j]) and after its last (in_dirs[n]),
// replayed from the input direction with the same optics as the tracer.
void replay_directions(const ProtrusionSetup& setup, const ExitPath& exit,
                       std::vector<Eigen::Vector3d>& dirs) {
  dirs.clear();
  dirs.push_back(exit.input_direction_in_stone);
  for (size_t j = 0; j < exit.path.size(); ++j) {
    const auto out = event_direction(dirs.back(), facet_of(setup, exit.path[j]).normal_in_stone,
                                     event_at(exit, j), setup.n_stone);
    dirs.push_back(out ? *out : dirs.back());  // the tracer never emits a totally reflected T
  }
}

// The last step whose facet is one of the edge's: where the edge cut this side.
int edge_step(const ExitPath& exit, int facet_a, int facet_b) {
  for (int j = static_cast<int>(exit.path.size()) - 1; j >= 0; --j) {
    if (exit.path[j] == facet_a || exit.path[j] == facet_b) return j;
  }
  return -1;
}

// The side's midpoint carried back along the beam from its exit facet to facet `step`: a
// point of the edge (the side is the edge's shadow).
Eigen::Vector3d apex_on_edge(const ProtrusionSetup& setup, const ExitPath& exit,
                             const std::vector<Eigen::Vector3d>& dirs, int step,
                             Eigen::Vector3d p) {
  for (int j = static_cast<int>(exit.path.size()) - 1; j > step; --j) {
    const Facet& f = facet_of(setup, exit.path[j - 1]);
    const double along = f.normal_in_stone.dot(dirs[j]);
    if (std::abs(along) < 1e-15) break;
    p -= (f.normal_in_stone.dot(p) - f.distance_mm) / along * dirs[j];
  }
  return p;
}

// The facet (index into the stone's facets) where a ray inside the stone leaves the solid,
// and the distance to it; faces `skip_a` and `skip_b` (the ones it starts on) are skipped.
int next_facet(const StoneFaces& faces, const Eigen::Vector3d& p, const Eigen::Vector3d& d,
               int skip_a, int skip_b, double* t_mm) {
  int best = -1;
  double best_t = std::numeric_limits<double>::infinity();
  for (const auto& face : faces.faces) {
    if (face.facet == skip_a || face.facet == skip_b) continue;
    const double along = face.normal_in_stone.dot(d);
    if (!(along > 0.0)) continue;
    const double t = (face.distance_mm - face.normal_in_stone.dot(p)) / along;
    if (t < best_t) {
      best_t = t;
      best = face.facet;
    }
  }
  *t_mm = best_t;
  return best;
}

struct EdgeRayResult {
  bool reached = false;
  ProtrusionEnd stop = ProtrusionEnd::kTrace;
  Eigen::Vector3d point_in_stone = Eigen::Vector3d::Zero();  // where it leaves the stone
  Eigen::Vector3d direction_in_stone = Eigen::Vector3d::Zero();
  double flux_fraction = 1.0;  // Fresnel factors from the edge on
};

// One edge ray from the apex at step `step`, through the rest of the beam's path. The
// analytic model follows the path's planes; the sampled one the stone's actual facets.
EdgeRayResult follow_edge_ray(const ProtrusionSetup& setup, const ExitPath& exit,
                              const Eigen::Vector3d& incoming, const Eigen::Vector3d& normal,
                              int step, int other_facet, const Eigen::Vector3d& apex) {
  EdgeRayResult r;
  const EdgeEvent first = event_at(exit, static_cast<size_t>(step));
  const auto v0 = event_direction(incoming, normal, first, setup.n_stone);
  if (!v0) {
    r.stop = ProtrusionEnd::kTotalReflection;
    return r;
  }
  const bool with_fresnel = setup.model == EdgeModel::kSampled;
  if (with_fresnel) r.flux_fraction = event_flux_fraction(incoming, normal, first, setup.n_stone);
  Eigen::Vector3d v = *v0;
  Eigen::Vector3d p = apex;
  int on_a = exit.path[step], on_b = other_facet;
  for (size_t j = static_cast<size_t>(step) + 1; j < exit.path.size(); ++j) {
    const Facet& f = facet_of(setup, exit.path[j]);
    double t = 0.0;
    if (setup.model == EdgeModel::kSampled) {
      const int hit = next_facet(*setup.faces, p, v, on_a, on_b, &t);
      if (hit != exit.path[j]) {
        r.stop = ProtrusionEnd::kDiverged;
        return r;
      }
    } else {
      const double along = f.normal_in_stone.dot(v);
      t = along > 0.0 ? (f.distance_mm - f.normal_in_stone.dot(p)) / along : -1.0;
      if (!(t >= -1e-9)) {
        r.stop = ProtrusionEnd::kDiverged;
        return r;
      }
    }
    p += t * v;
    const EdgeEvent event = event_at(exit, j);
    const auto out = event_direction(v, f.normal_in_stone, event, setup.n_stone);
    if (!out) {
      r.stop = ProtrusionEnd::kTotalReflection;
      return r;
    }
    if (with_fresnel)
      r.flux_fraction *= event_flux_fraction(v, f.normal_in_stone, event, setup.n_stone);
    v = *out;
    on_a = exit.path[j];
    on_b = -1;
  }
  r.reached = true;
  r.point_in_stone = p;
  r.direction_in_stone = v;
  return r;
}

Eigen::Vector3d linearised_exit_direction(const ProtrusionSetup& setup, const ExitPath& exit,
                                          const std::vector<Eigen::Vector3d>& dirs, int step,
                                          const EdgeTurn& turn) {
  const Facet& own = facet_of(setup, exit.path[step]);
  Eigen::Vector3d dv =
      event_direction_derivative(dirs[step], Eigen::Vector3d::Zero(), own.normal_in_stone,
                                 turn.normal_derivative(0.0), event_at(exit, step), setup.n_stone);
  for (size_t j = static_cast<size_t>(step) + 1; j < exit.path.size(); ++j) {
    dv = event_direction_derivative(dirs[j], dv, facet_of(setup, exit.path[j]).normal_in_stone,
                                    Eigen::Vector3d::Zero(), event_at(exit, j), setup.n_stone);
  }
  return dv;
}

// The edge's flux per radian of turn, up to a constant: radius of curvature (width per
// radian) x projected width (cos of incidence on the local normal) x Fresnel factors.
// `normal` is the edge's normal at the turn alpha, turn.normal(alpha).
double flux_per_turn(const EdgeProfile& profile, const EdgeTurn& turn, double alpha,
                     const Eigen::Vector3d& normal, const Eigen::Vector3d& incoming,
                     double fresnel) {
  const double s = turn.turn_rad > 0 ? alpha / turn.turn_rad : 0.0;
  const double radius = edge_radius_mm(profile.radius_mm, profile.curvature_per_mm, s);
  return radius * std::abs(normal.dot(incoming)) * fresnel;
}

std::optional<Eigen::Vector3d> screen_point(const Screen& screen, const Eigen::Vector3d& p,
                                            const Eigen::Vector3d& d) {
  const double t = screen_distance_mm(screen, p, d);
  if (!(t > 0.0)) return std::nullopt;
  return Eigen::Vector3d(p + t * d);
}

void add_curve(const ProtrusionSetup& setup, const ExitPath& exit, const EdgeProfile& profile,
               const EdgeTurn& turn, int step, int other, const Eigen::Vector3d& incoming,
               const Eigen::Vector3d& apex, Protrusion* out) {
  const int samples =
      setup.model == EdgeModel::kSampled ? std::max(2, setup.samples) : kAnalyticCurveSamples;
  double flux_at_start = 0.0;
  out->end = ProtrusionEnd::kTrace;
  out->curve.reserve(static_cast<size_t>(samples) + 1);
  for (int i = 0; i <= samples; ++i) {
    const double alpha = turn.turn_rad * i / samples;
    const Eigen::Vector3d normal = turn.normal(alpha);  // one sincos per edge ray
    const EdgeRayResult ray = follow_edge_ray(setup, exit, incoming, normal, step, other, apex);
    if (!ray.reached) {
      out->end = ray.stop;
      break;
    }
    ProtrusionPoint point;
    point.turn_rad = alpha;
    point.direction_in_rig = setup.rig_from_stone * ray.direction_in_stone;
    const Eigen::Vector3d p_rig =
        setup.rig_from_stone * ray.point_in_stone + setup.rig_from_stone_t_mm;
    point.screen_in_rig = screen_point(*setup.screen, p_rig, point.direction_in_rig);
    const double flux = flux_per_turn(profile, turn, alpha, normal, incoming, ray.flux_fraction);
    if (i == 0) flux_at_start = flux;
    point.flux_rel = flux_at_start > 0 ? flux / flux_at_start : 0.0;
    out->end_turn_rad = alpha;
    out->curve.push_back(point);
  }
}

// The curve's tangent on the screen at the trace, from the exit point p along d turning by dd.
std::optional<Eigen::Vector3d> screen_tangent(const Screen& screen, const Eigen::Vector3d& p,
                                              const Eigen::Vector3d& d, const Eigen::Vector3d& dd) {
  const double t = screen_distance_mm(screen, p, d);
  if (!(t > 0.0)) return std::nullopt;
  const Eigen::Vector3d normal = screen_normal_at(screen, p + t * d);
  const double along = normal.dot(d);
  if (std::abs(along) < 1e-15) return std::nullopt;
  const Eigen::Vector3d dx = dd - normal.dot(dd) / along * d;
  if (!(dx.norm() > 0.0)) return std::nullopt;
  return Eigen::Vector3d(dx.normalized());
}

}  // namespace

EdgeProfile edge_profile(const Stone& stone, int facet_a, int facet_b) {
  EdgeProfile profile;
  if (!stone.edges) return profile;
  profile.radius_mm = stone.edges->rounding_radius_mm;
  if (stone.edges->overrides.empty()) return profile;
  const std::string& a = stone.facets[static_cast<size_t>(facet_a)].name;
  const std::string& b = stone.facets[static_cast<size_t>(facet_b)].name;
  for (const EdgeOverride& o : stone.edges->overrides) {
    const bool same = o.facet_a == a && o.facet_b == b;
    const bool swapped = o.facet_a == b && o.facet_b == a;
    if (!same && !swapped) continue;
    profile = o.profile;
    if (swapped) std::reverse(profile.curvature_per_mm.begin(), profile.curvature_per_mm.end());
  }
  return profile;
}

std::vector<Protrusion> exit_beam_protrusions(const ProtrusionSetup& setup, const ExitPath& exit) {
  std::vector<Protrusion> result;
  if (exit.sides.empty() || exit.path.empty()) return result;
  // One buffer per thread for the replayed directions: no allocation per exit beam.
  thread_local std::vector<Eigen::Vector3d> dirs;
  replay_directions(setup, exit, dirs);
  const Eigen::Vector3d exit_direction_in_rig = setup.rig_from_stone * dirs.back();
  result.reserve(exit.sides.size());
  for (const BeamEdgeSide& side : exit.sides) {
    const int step = edge_step(exit, side.facet_a, side.facet_b);
    if (step < 0) continue;
    const int own = exit.path[step];
    const int other = own == side.facet_a ? side.facet_b : side.facet_a;
    const EdgeProfile profile = edge_profile(*setup.stone, own, other);
    if (!(profile.radius_mm > 0.0) && profile.curvature_per_mm.empty()) continue;
    EdgeTurn turn;
    if (!make_edge_turn(facet_of(setup, own).normal_in_stone,
                        facet_of(setup, other).normal_in_stone, &turn)) {
      continue;
    }
    Protrusion p;
    p.facet_a = own;
    p.facet_b = other;
    p.step = step;
    p.turn_rad = turn.turn_rad;
    const Eigen::Vector3d dv = linearised_exit_direction(setup, exit, dirs, step, turn);
    const Eigen::Vector3d dv_rig = setup.rig_from_stone * dv;
    if (dv_rig.norm() > 0.0) p.tangent_in_rig = dv_rig.normalized();
    const Eigen::Vector3d apex = apex_on_edge(setup, exit, dirs, step, side.midpoint_in_stone);
    const Eigen::Vector3d exit_point_rig =
        setup.rig_from_stone * side.midpoint_in_stone + setup.rig_from_stone_t_mm;
    p.screen_tangent_in_rig =
        screen_tangent(*setup.screen, exit_point_rig, exit_direction_in_rig, dv_rig);
    add_curve(setup, exit, profile, turn, step, other, dirs[step], apex, &p);
    if (step + 1 == static_cast<int>(exit.path.size())) {
      p.exact_cone = true;
      p.cone_apex_in_rig = setup.rig_from_stone * apex + setup.rig_from_stone_t_mm;
      p.cone_axis_in_rig = setup.rig_from_stone * turn.e;
      p.cone_cos_half_angle = turn.e.dot(dirs.back());
    }
    result.push_back(std::move(p));
  }
  return result;
}

}  // namespace facetlab::forward
