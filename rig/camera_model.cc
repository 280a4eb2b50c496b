#include "rig/camera_model.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace facetlab::rig {
namespace {

// A polynomial in s = r^2 (normalised radius squared), coefficients from s^0 up.
using Polynomial = std::array<double, 7>;

// The radial slope d/dr [r R(r^2)] = P(s) / D(s)^2 with R = N / D (distort_normalised):
// P = N D + 2 s (N' D - N D'), primes d/ds. Returns P; *denominator gets D.
Polynomial radial_slope_numerator(const std::array<double, kDistortionSlots>& k,
                                  Polynomial* denominator) {
  const std::array<double, 4> n = {1.0, k[0], k[1], k[4]};
  const std::array<double, 4> d = {1.0, k[5], k[6], k[7]};
  const std::array<double, 3> dn = {k[0], 2.0 * k[1], 3.0 * k[4]};
  const std::array<double, 3> dd = {k[5], 2.0 * k[6], 3.0 * k[7]};
  Polynomial p{};
  for (std::size_t i = 0; i < 4; ++i)
    for (std::size_t j = 0; j < 4; ++j) p[i + j] += n[i] * d[j];
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < 4; ++j) p[i + j + 1] += 2.0 * (dn[i] * d[j] - n[j] * dd[i]);
  *denominator = Polynomial{};
  std::copy(d.begin(), d.end(), denominator->begin());
  return p;
}

double evaluate(const Polynomial& c, double s) {
  double value = 0.0;
  for (std::size_t j = c.size(); j-- > 0;) value = value * s + c[j];
  return value;
}

// Whether c > 0 on all of [0, s_max]: at grid points s_i = i h it exceeds L h / 2, L the
// bound sum j |c_j| s_max^(j-1) on |c'| there (every s is within h / 2 of a grid point),
// plus a margin for the rounding of the evaluation.
bool proven_positive(const Polynomial& c, double s_max) {
  constexpr int kSteps = 256;
  double lipschitz = 0.0;
  double magnitude = std::abs(c[0]);
  for (std::size_t j = 1; j < c.size(); ++j) {
    lipschitz += j * std::abs(c[j]) * std::pow(s_max, static_cast<double>(j - 1));
    magnitude += std::abs(c[j]) * std::pow(s_max, static_cast<double>(j));
  }
  const double step = s_max / kSteps;
  const double margin = 0.5 * lipschitz * step + 1e-12 * magnitude;
  if (!(margin < 1e300)) return false;  // not finite
  for (int i = 0; i <= kSteps; ++i)
    if (!(evaluate(c, i * step) > margin)) return false;
  return true;
}

}  // namespace

bool radial_slope_proven_positive(const std::array<double, kDistortionSlots>& k, double r2_max) {
  if (!(r2_max >= 0.0)) return false;
  Polynomial denominator;
  const Polynomial numerator = radial_slope_numerator(k, &denominator);
  // D > 0 throughout as well: D(0) = 1, and a zero of D is a pole of the map.
  return proven_positive(numerator, r2_max) && proven_positive(denominator, r2_max);
}

bool within_proven_unfolded(const std::array<double, kDistortionSlots>& k, double radius2) {
  struct ProvenLens {
    std::array<double, kDistortionSlots> k{};
    double radius2 = -1.0;  // proven up to here; -1: empty slot
  };
  constexpr std::size_t kLenses = 4;
  thread_local std::array<ProvenLens, kLenses> lenses;
  thread_local std::size_t next_slot = 0;
  ProvenLens* lens = nullptr;
  for (ProvenLens& candidate : lenses)
    if (candidate.radius2 >= 0.0 && candidate.k == k) lens = &candidate;
  if (lens != nullptr && radius2 <= lens->radius2) return true;
  for (const double target : {2.0 * radius2, radius2}) {
    if (!radial_slope_proven_positive(k, target)) continue;
    if (lens == nullptr) {
      lens = &lenses[next_slot];
      next_slot = (next_slot + 1) % kLenses;
      *lens = ProvenLens{k, target};
    }
    lens->radius2 = std::max(lens->radius2, target);
    return true;
  }
  return false;
}

}  // namespace facetlab::rig
