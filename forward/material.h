#pragma once

#include <optional>
#include <string>
#include <vector>

namespace facetlab::forward {

// Refractive index n(lambda) of the stone material, relative to the surrounding air.
// Cauchy: n = A + B / lambda^2 + C / lambda^4; Sellmeier: n^2 = 1 + sum B_i lambda^2 /
// (lambda^2 - C_i); lambda in micrometres, as the glass catalogues print the coefficients.
struct RefractiveIndexModel {
  enum class Kind { kConstant, kCauchy, kSellmeier };
  Kind kind = Kind::kConstant;
  double constant = 1.5;
  std::vector<double> cauchy;       // A, B [um^2], C [um^4] (C optional)
  std::vector<double> sellmeier_b;  // dimensionless
  std::vector<double> sellmeier_c;  // um^2

  double at(double wavelength_nm) const;
};

// Absorption coefficient beta of Beer's law (thesis eq. 7.3), per mm. Either one constant or
// a table over wavelength, interpolated linearly and held constant beyond its ends.
struct AbsorptionModel {
  double constant_per_mm = 0.0;
  std::vector<double> table_wavelength_nm;
  std::vector<double> table_per_mm;

  double at(double wavelength_nm) const;
  bool is_clear() const;
};

struct Material {
  std::string name;  // a name from the table below, or empty for a custom material
  RefractiveIndexModel refractive_index;
  AbsorptionModel absorption;

  double index_at(double wavelength_nm) const { return refractive_index.at(wavelength_nm); }
  double absorption_per_mm_at(double wavelength_nm) const { return absorption.at(wavelength_nm); }
};

// The sodium D line, where catalogues quote n_d; the default wavelength of facetlab.
inline constexpr double kSodiumDWavelengthNm = 589.3;

// Shipped materials (docs/materials.md gives their sources): crown_glass (Schott N-BK7),
// lead_crystal, cubic_zirconia, diamond, moissanite. Returns nullopt for an unknown name.
std::optional<Material> named_material(const std::string& name);
std::vector<std::string> named_material_names();

// Throws InputError(where + problem) when a model cannot be evaluated over the visible
// range (e.g. n < 1, a Sellmeier pole inside 380..780 nm, negative absorption).
void validate_material(const Material& material, const std::string& where);

}  // namespace facetlab::forward
