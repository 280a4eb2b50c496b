#include "render/beam_profile.h"

#include <Eigen/Geometry>
#include <cmath>

#include "util/error.h"
#include "util/math.h"

namespace facetlab::render {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// The affine map x -> M x + t.
struct Affine {
  Matrix3d m = Matrix3d::Identity();
  Vector3d t = Vector3d::Zero();
};

// Then: projection along d onto the plane n . x = h (x - ((n . x - h) / (n . d)) d).
Affine then_project(const Affine& a, const Vector3d& d, const Vector3d& n, double h) {
  const double nd = n.dot(d);
  const Matrix3d p = Matrix3d::Identity() - d * n.transpose() / nd;
  return {p * a.m, p * a.t + (h / nd) * d};
}

// The input beam's centre and equal-area footprint radius (in the rig frame).
void footprint(const forward::SceneBeam& beam, Vector3d* centre, double* radius_mm) {
  if (beam.radius_mm > 0) {
    *centre = beam.center_in_rig;
    *radius_mm = beam.radius_mm;
    return;
  }
  const Vector3d d = beam.direction_in_rig.normalized();
  Vector3d sum = Vector3d::Zero();
  for (const Vector3d& p : beam.polygon_in_rig) sum += p;
  *centre = sum / static_cast<double>(beam.polygon_in_rig.size());
  double twice_area = 0;
  const size_t n = beam.polygon_in_rig.size();
  for (size_t k = 0; k < n; ++k) {
    twice_area +=
        d.dot((beam.polygon_in_rig[k] - *centre).cross(beam.polygon_in_rig[(k + 1) % n] - *centre));
  }
  *radius_mm = std::sqrt(std::abs(0.5 * twice_area) / kPi);
}

}  // namespace

const char* beam_profile_name(BeamProfileKind kind) {
  return kind == BeamProfileKind::kGaussian ? "gaussian" : "flat-top";
}

BeamProfileKind parse_beam_profile(const std::string& text, const std::string& source) {
  if (text == "flat-top") return BeamProfileKind::kFlatTop;
  if (text == "gaussian") return BeamProfileKind::kGaussian;
  throw InputError(located(source, text, "must be flat-top or gaussian"));
}

double ExitBeamProfile::weight_at(const Vector3d& screen_point_in_rig) const {
  if (flat) return 1.0;
  return scale *
         std::exp(-2.0 * (linear * screen_point_in_rig + offset).squaredNorm() * inverse_w2);
}

std::vector<ExitBeamProfile> exit_beam_profiles(const forward::Stone& stone,
                                                const forward::Scene& scene,
                                                const forward::TraceResult& result,
                                                const BeamProfile& profile) {
  std::vector<ExitBeamProfile> out(result.exit_beams.size());
  if (profile.kind == BeamProfileKind::kFlatTop) return out;
  if (!(profile.radius_1e2_mm >= 0) || !std::isfinite(profile.radius_1e2_mm)) {
    throw InputError(located("beam profile", "radius", "must be >= 0 mm"));
  }
  if (!result.tree) {
    throw InputError(located("beam profile", "gaussian", "needs the trace's beam tree"));
  }
  const Matrix3d& r = scene.stone_pose.rig_from_stone_rotation;
  const Vector3d& t = scene.stone_pose.rig_from_stone_translation_mm;
  const std::vector<forward::BeamTreeNode>& nodes = result.tree->nodes;
  for (size_t k = 0; k < result.exit_beams.size(); ++k) {
    const forward::ExitBeam& exit = result.exit_beams[k];
    if (exit.tree_node < 0 || exit.input_beam < 0 ||
        exit.input_beam >= static_cast<int>(scene.beams.size())) {
      continue;  // stays flat
    }
    Vector3d centre_rig;
    double footprint_mm = 0;
    footprint(scene.beams[static_cast<size_t>(exit.input_beam)], &centre_rig, &footprint_mm);
    const double w = profile.radius_1e2_mm > 0 ? profile.radius_1e2_mm : footprint_mm;
    // Screen point (rig) -> stone frame -> back along the exit direction to the exit facet,
    // then along each segment's arriving direction to the facet before, to the input plane.
    Affine a{r.transpose(), -(r.transpose() * t)};
    Vector3d along = nodes[static_cast<size_t>(exit.tree_node)].direction_in_stone;
    int node = nodes[static_cast<size_t>(exit.tree_node)].parent;
    Vector3d input_direction = along;
    while (node >= 0) {
      const forward::BeamTreeNode& n = nodes[static_cast<size_t>(node)];
      if (n.edge == 'S' && n.facet >= 0) {
        const forward::Facet& facet = stone.facets[static_cast<size_t>(n.facet)];
        a = then_project(a, along, facet.normal_in_stone, facet.distance_mm);
        along = n.direction_in_stone;  // arriving at this facet, from the one before
      }
      if (n.parent < 0) input_direction = n.direction_in_stone;
      node = n.parent;
    }
    // Across the input beam, from its centre: (I - d d^T) (x - c).
    const Vector3d d = input_direction.normalized();
    const Vector3d centre = r.transpose() * (centre_rig - t);
    const Matrix3d across = Matrix3d::Identity() - d * d.transpose();
    ExitBeamProfile& p = out[k];
    p.flat = false;
    p.linear = across * a.m;
    p.offset = across * (a.t - centre);
    p.inverse_w2 = 1.0 / (w * w);
    // Footprint area / integral of exp(-2 r^2 / w^2) over the equal-area disc.
    const double x = 2.0 * footprint_mm * footprint_mm / (w * w);
    p.scale = x / (1.0 - std::exp(-x));
  }
  return out;
}

}  // namespace facetlab::render
