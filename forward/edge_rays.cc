#include "forward/edge_rays.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "forward/optics/fresnel.h"
#include "forward/optics/snell.h"

namespace facetlab::forward {
namespace {

// Indices on the incident and the far side of a transmission.
void transmission_indices(const EdgeEvent& event, double n_stone, double* n_i, double* n_o) {
  *n_i = event.from_inside ? n_stone : 1.0;
  *n_o = event.from_inside ? 1.0 : n_stone;
}

}  // namespace

Eigen::Vector3d EdgeTurn::normal(double alpha_rad) const {
  return std::cos(alpha_rad) * n_a + std::sin(alpha_rad) * m;
}

Eigen::Vector3d EdgeTurn::normal_derivative(double alpha_rad) const {
  return -std::sin(alpha_rad) * n_a + std::cos(alpha_rad) * m;
}

bool make_edge_turn(const Eigen::Vector3d& n_a, const Eigen::Vector3d& n_b, EdgeTurn* turn) {
  const Eigen::Vector3d cross = n_a.cross(n_b);
  const double sin_turn = cross.norm();
  if (!(sin_turn > 1e-12)) return false;
  turn->n_a = n_a;
  turn->e = cross / sin_turn;
  turn->m = (n_b - n_a.dot(n_b) * n_a).normalized();
  turn->turn_rad = std::atan2(sin_turn, n_a.dot(n_b));
  return true;
}

std::optional<Eigen::Vector3d> event_direction(const Eigen::Vector3d& v, const Eigen::Vector3d& n,
                                               const EdgeEvent& event, double n_stone) {
  if (event.kind == 'R') return Reflect<double>(v, n);
  double n_i = 1.0, n_o = 1.0;
  transmission_indices(event, n_stone, &n_i, &n_o);
  Eigen::Vector3d out;
  if (!Refract<double>(v, n, n_i, n_o, &out)) return std::nullopt;
  return out;
}

Eigen::Vector3d event_direction_derivative(const Eigen::Vector3d& v, const Eigen::Vector3d& dv,
                                           const Eigen::Vector3d& n, const Eigen::Vector3d& dn,
                                           const EdgeEvent& event, double n_stone) {
  if (event.kind == 'R') {
    const double vn = v.dot(n);
    return dv - 2.0 * ((dv.dot(n) + v.dot(dn)) * n + vn * dn);
  }
  double n_i = 1.0, n_o = 1.0;
  transmission_indices(event, n_stone, &n_i, &n_o);
  const IncidentSide<double> side = incident_side<double>(v, n);
  const double sign = side.n_toward_incident.dot(n) > 0 ? 1.0 : -1.0;
  const Eigen::Vector3d& m = side.n_toward_incident;
  const Eigen::Vector3d dm = sign * dn;
  const double eta = n_i / n_o;
  const double cos_i = side.cos_incident;
  const double cos_t = std::sqrt(std::max(0.0, cos2_transmitted(cos_i, n_i, n_o)));
  const double d_cos_i = -(dv.dot(m) + v.dot(dm));
  const double d_cos_t = cos_t > 0 ? eta * eta * cos_i * d_cos_i / cos_t : 0.0;
  return eta * dv + (eta * d_cos_i - d_cos_t) * m + (eta * cos_i - cos_t) * dm;
}

double event_flux_fraction(const Eigen::Vector3d& v, const Eigen::Vector3d& n,
                           const EdgeEvent& event, double n_stone) {
  const IncidentSide<double> side = incident_side<double>(v, n);
  const double n_in = event.from_inside ? n_stone : 1.0;
  const double n_out = event.from_inside ? 1.0 : n_stone;
  const FresnelResult<double> f = fresnel<double>(side.cos_incident, n_in, n_out);
  if (event.kind == 'R') return f.reflectance_unpolarised();
  return f.total_reflection ? 0.0 : f.transmittance_unpolarised();
}

double edge_radius_mm(double constant_radius_mm, const std::vector<double>& curvature_per_mm,
                      double s) {
  if (curvature_per_mm.size() < 2) return constant_radius_mm;
  const double x = std::clamp(s, 0.0, 1.0) * static_cast<double>(curvature_per_mm.size() - 1);
  const size_t i = std::min(static_cast<size_t>(x), curvature_per_mm.size() - 2);
  const double f = x - static_cast<double>(i);
  return 1.0 / ((1.0 - f) * curvature_per_mm[i] + f * curvature_per_mm[i + 1]);
}

}  // namespace facetlab::forward
