#include "forward/material.h"

#include <algorithm>
#include <cmath>

#include "util/error.h"

namespace facetlab::forward {

double RefractiveIndexModel::at(double wavelength_nm) const {
  const double lambda_um = wavelength_nm * 1e-3;
  const double lambda2 = lambda_um * lambda_um;
  switch (kind) {
    case Kind::kConstant:
      return constant;
    case Kind::kCauchy: {
      double n = 0.0;
      double power = 1.0;  // lambda^(-2k)
      for (double coefficient : cauchy) {
        n += coefficient * power;
        power /= lambda2;
      }
      return n;
    }
    case Kind::kSellmeier: {
      double n2 = 1.0;
      for (size_t i = 0; i < sellmeier_b.size(); ++i) {
        n2 += sellmeier_b[i] * lambda2 / (lambda2 - sellmeier_c[i]);
      }
      return std::sqrt(n2);
    }
  }
  return constant;
}

double AbsorptionModel::at(double wavelength_nm) const {
  if (table_wavelength_nm.empty()) return constant_per_mm;
  const auto& x = table_wavelength_nm;
  if (wavelength_nm <= x.front()) return table_per_mm.front();
  if (wavelength_nm >= x.back()) return table_per_mm.back();
  const size_t hi =
      static_cast<size_t>(std::upper_bound(x.begin(), x.end(), wavelength_nm) - x.begin());
  const size_t lo = hi - 1;
  const double t = (wavelength_nm - x[lo]) / (x[hi] - x[lo]);
  return table_per_mm[lo] + t * (table_per_mm[hi] - table_per_mm[lo]);
}

bool AbsorptionModel::is_clear() const {
  if (table_wavelength_nm.empty()) return constant_per_mm == 0.0;
  return std::all_of(table_per_mm.begin(), table_per_mm.end(), [](double b) { return b == 0.0; });
}

namespace {

Material sellmeier_material(const std::string& name, std::vector<double> b, std::vector<double> c) {
  Material m;
  m.name = name;
  m.refractive_index.kind = RefractiveIndexModel::Kind::kSellmeier;
  m.refractive_index.sellmeier_b = std::move(b);
  m.refractive_index.sellmeier_c = std::move(c);
  return m;
}

}  // namespace

std::optional<Material> named_material(const std::string& name) {
  if (name == "crown_glass") {  // Schott N-BK7 datasheet, n_d = 1.5168
    return sellmeier_material(name, {1.03961212, 0.231792344, 1.01046945},
                              {0.00600069867, 0.0200179144, 103.560653});
  }
  if (name == "lead_crystal") {  // 24-30 % PbO crystal glass, n_d ~ 1.555, Abbe ~ 44
    Material m;
    m.name = name;
    m.refractive_index.kind = RefractiveIndexModel::Kind::kCauchy;
    m.refractive_index.cauchy = {1.5360, 0.00652};
    return m;
  }
  if (name == "cubic_zirconia") {  // Wood & Nassau 1982, Y2O3-stabilised ZrO2, n_d ~ 2.176
    return sellmeier_material(name, {1.347091, 2.117788, 9.452943},
                              {0.062543 * 0.062543, 0.166739 * 0.166739, 24.320570 * 24.320570});
  }
  if (name == "diamond") {  // Peter 1923, n_d ~ 2.417
    return sellmeier_material(name, {0.3306, 4.3356}, {0.1750 * 0.1750, 0.1060 * 0.1060});
  }
  if (name == "moissanite") {  // 6H-SiC ordinary ray, Shaffer 1971, n_d ~ 2.647
    return sellmeier_material(name, {5.5394}, {0.026945});
  }
  return std::nullopt;
}

std::vector<std::string> named_material_names() {
  return {"crown_glass", "lead_crystal", "cubic_zirconia", "diamond", "moissanite"};
}

void validate_material(const Material& material, const std::string& where) {
  const auto& n = material.refractive_index;
  if (n.kind == RefractiveIndexModel::Kind::kCauchy && n.cauchy.empty()) {
    throw InputError(where + "Cauchy model needs at least the coefficient A");
  }
  if (n.kind == RefractiveIndexModel::Kind::kSellmeier &&
      (n.sellmeier_b.empty() || n.sellmeier_b.size() != n.sellmeier_c.size())) {
    throw InputError(where + "Sellmeier model needs B and C lists of equal, non-zero length");
  }
  for (double nm = 380.0; nm <= 780.0; nm += 10.0) {
    const double value = n.at(nm);
    if (!std::isfinite(value) || value < 1.0 || value > 10.0) {
      throw InputError(where + "refractive index " + std::to_string(value) + " at " +
                       std::to_string(static_cast<int>(nm)) +
                       " nm is outside 1..10 (a model pole in the visible range?)");
    }
  }
  const auto& a = material.absorption;
  if (!std::isfinite(a.constant_per_mm) || a.constant_per_mm < 0.0) {
    throw InputError(where + "absorption_per_mm must be a finite number >= 0");
  }
  if (a.table_wavelength_nm.size() != a.table_per_mm.size()) {
    throw InputError(where + "absorption table needs wavelength_nm and per_mm of equal length");
  }
  for (size_t i = 0; i < a.table_per_mm.size(); ++i) {
    if (!std::isfinite(a.table_per_mm[i]) || a.table_per_mm[i] < 0.0) {
      throw InputError(where + "absorption table values must be finite and >= 0");
    }
    if (i > 0 && !(a.table_wavelength_nm[i] > a.table_wavelength_nm[i - 1])) {
      throw InputError(where + "absorption table wavelengths must increase");
    }
  }
}

}  // namespace facetlab::forward
