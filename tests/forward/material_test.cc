#include "forward/material.h"

#include <gtest/gtest.h>

#include <cmath>

#include "util/error.h"

namespace facetlab::forward {
namespace {

// n_d at the helium d line (587.6 nm) as the sources print it (docs/materials.md).
TEST(Material, NamedMaterialsMatchTheirSources) {
  EXPECT_NEAR(named_material("crown_glass")->index_at(587.56), 1.5168, 1e-4);  // Schott N-BK7
  EXPECT_NEAR(named_material("diamond")->index_at(587.56), 2.4173, 1e-3);      // Peter 1923
  // Gemmological references give CZ an RI of 2.15-2.18 (GIA gem reference guide).
  EXPECT_GE(named_material("cubic_zirconia")->index_at(587.56), 2.15);
  EXPECT_LE(named_material("cubic_zirconia")->index_at(587.56), 2.18);
  EXPECT_NEAR(named_material("moissanite")->index_at(587.56), 2.647, 3e-3);  // 6H-SiC n_o
  const double lead = named_material("lead_crystal")->index_at(587.56);
  EXPECT_GE(lead, 1.545);  // EU directive 69/493/EEC lower bound for lead crystal
  EXPECT_LE(lead, 1.56);
  EXPECT_FALSE(named_material("unobtainium").has_value());
  for (const auto& name : named_material_names()) {
    EXPECT_NO_THROW(validate_material(*named_material(name), name + ": "));
    // Normal dispersion: blue bends more than red.
    EXPECT_GT(named_material(name)->index_at(486.1), named_material(name)->index_at(656.3)) << name;
  }
}

TEST(Material, CauchyAndAbsorptionTable) {
  RefractiveIndexModel cauchy;
  cauchy.kind = RefractiveIndexModel::Kind::kCauchy;
  cauchy.cauchy = {1.5, 0.004, 0.0001};
  const double lambda_um = 0.5;
  EXPECT_DOUBLE_EQ(cauchy.at(500.0),
                   1.5 + 0.004 / (lambda_um * lambda_um) + 0.0001 / std::pow(lambda_um, 4));
  AbsorptionModel table;
  table.table_wavelength_nm = {400, 500, 700};
  table.table_per_mm = {1.0, 3.0, 0.0};
  EXPECT_DOUBLE_EQ(table.at(450), 2.0);  // halfway between 1 and 3
  EXPECT_DOUBLE_EQ(table.at(650), 0.75);
  EXPECT_DOUBLE_EQ(table.at(300), 1.0);  // held at the ends
  EXPECT_DOUBLE_EQ(table.at(900), 0.0);
  EXPECT_FALSE(table.is_clear());
}

TEST(Material, ValidationRejectsUnphysicalModels) {
  Material m;
  m.refractive_index.kind = RefractiveIndexModel::Kind::kSellmeier;
  m.refractive_index.sellmeier_b = {1.0};
  m.refractive_index.sellmeier_c = {0.25};  // pole at 500 nm
  EXPECT_THROW(validate_material(m, "x: "), InputError);
  Material negative;
  negative.absorption.constant_per_mm = -0.1;
  EXPECT_THROW(validate_material(negative, "x: "), InputError);
}

}  // namespace
}  // namespace facetlab::forward
