#include "forward/cuts.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "tests/forward/cut_test_support.h"
#include "util/math.h"

#if __has_include(<ceres/jet.h>)
#include <ceres/jet.h>
#define FACETLAB_TEST_HAS_JET 1
#endif

namespace facetlab::forward {
namespace {

using test::cut;
using test::Params;

// ---------------------------------------------------------------------------------------
// The templated planes

void expect_same_bits(const std::vector<Plane<double>>& planes, const std::vector<Facet>& facets) {
  ASSERT_EQ(planes.size(), facets.size());
  for (size_t i = 0; i < planes.size(); ++i) {
    for (int c = 0; c < 3; ++c) EXPECT_EQ(planes[i].normal[c], facets[i].normal_in_stone[c]);
    EXPECT_EQ(planes[i].distance_mm, facets[i].distance_mm);
  }
}

// A made stone's recorded parameters in catalogue order, as make_cut reads them: the same
// numbers move the planes and fix the facet set.
class Recorded {
 public:
  explicit Recorded(const Stone& stone)
      : values_(catalogue_order_values(*find_cut(stone.cut->type), stone.cut->parameters)) {}
  CutValues<double> values() const { return {values_.data(), values_.data()}; }

 private:
  std::vector<double> values_;
};

TEST(CutsTemplate, DoublePlanesEqualTheFacetsBitForBit) {
  const Params chaton = {
      {"crown_angle_deg", 33.3}, {"girdle_thickness_pct", 2.5}, {"culet_pct", 4.0}};
  expect_same_bits(step_cut_planes(step_cut_parameters(kChatonOutline,
                                                       Recorded(cut("chaton", chaton)).values())),
                   cut("chaton", chaton).facets);
  const Params brilliant = {{"table_pct", 54.0}, {"girdle_thickness_pct", 3.0}, {"culet_pct", 1.0}};
  expect_same_bits(round_brilliant_planes(round_brilliant_parameters(
                       Recorded(cut("round_brilliant", brilliant)).values())),
                   cut("round_brilliant", brilliant).facets);
  const Params square = {{"girdle_thickness_pct", 2.0}, {"culet_pct", 3.0}};
  expect_same_bits(step_cut_planes(step_cut_parameters(kSquareOutline,
                                                       Recorded(cut("square", square)).values())),
                   cut("square", square).facets);
  expect_same_bits(flat_plate_planes(flat_square_parameters(Recorded(cut("flat_square")).values())),
                   cut("flat_square").facets);
  expect_same_bits(flat_plate_planes(flat_circle_parameters(Recorded(cut("flat_circle")).values())),
                   cut("flat_circle").facets);
  expect_same_bits(prism_planes(prism_parameters(Recorded(cut("prism")).values())),
                   cut("prism").facets);
}

#ifdef FACETLAB_TEST_HAS_JET
// With ceres::Jet the same construction gives the same values (bit for bit for the chaton,
// whose value parts run the same scalar double operations) and derivatives that match closed forms:
// chaton table height z_T = a (1 - t) tan(crown) -> dz_T/dt = -a tan(crown),
// dz_T/dcrown = a (1 - t) / cos^2(crown); crown normal z = cos(crown) -> d/dcrown = -sin.
TEST(CutsTemplate, JetPlanesCarryValuesAndDerivatives) {
  using Jet = ceres::Jet<double, 2>;
  const StepCutParameters<double> plain =
      step_cut_parameters(kChatonOutline, Recorded(cut("chaton")).values());
  StepCutParameters<Jet> p;
  p.outline = plain.outline;
  p.size_mm = Jet(plain.size_mm);
  p.crown_angle_rad = Jet(plain.crown_angle_rad, 0);
  p.pavilion_angle_rad = Jet(plain.pavilion_angle_rad);
  p.table_fraction = Jet(plain.table_fraction, 1);
  const std::vector<Plane<Jet>> planes = step_cut_planes(p);
  const std::vector<Plane<double>> reference = step_cut_planes(plain);
  ASSERT_EQ(planes.size(), reference.size());
  for (size_t i = 0; i < planes.size(); ++i) {
    for (int c = 0; c < 3; ++c) EXPECT_EQ(planes[i].normal[c].a, reference[i].normal[c]);
    EXPECT_EQ(planes[i].distance_mm.a, reference[i].distance_mm);
  }
  const double a = plain.size_mm / 2 * std::cos(kPi / 8);
  const double crown = plain.crown_angle_rad, t = plain.table_fraction;
  EXPECT_NEAR(planes[0].distance_mm.v[1], -a * std::tan(crown), 1e-14);
  EXPECT_NEAR(planes[0].distance_mm.v[0], a * (1 - t) / std::pow(std::cos(crown), 2), 1e-14);
  EXPECT_NEAR(planes[1].normal.z().v[0], -std::sin(crown), 1e-15);

  // The brilliant too: values match, and the unit normals stay unit to first order
  // (d|n|^2 = 2 n . dn = 0), which the normalised cross products must honour.
  const RoundBrilliantParameters<double> plain_b =
      round_brilliant_parameters(Recorded(cut("round_brilliant")).values());
  RoundBrilliantParameters<Jet> b;
  b.girdle_diameter_mm = Jet(plain_b.girdle_diameter_mm);
  b.crown_angle_rad = Jet(plain_b.crown_angle_rad, 0);
  b.pavilion_angle_rad = Jet(plain_b.pavilion_angle_rad, 1);
  b.table_fraction = Jet(plain_b.table_fraction);
  b.star_length_fraction = Jet(plain_b.star_length_fraction);
  b.lower_girdle_fraction = Jet(plain_b.lower_girdle_fraction);
  const std::vector<Plane<Jet>> jet_b = round_brilliant_planes(b);
  const std::vector<Plane<double>> ref_b = round_brilliant_planes(plain_b);
  ASSERT_EQ(jet_b.size(), 57u);
  for (size_t i = 0; i < jet_b.size(); ++i) {
    // Eigen vectorises the double cross products and norms but not the Jet ones, so the sums
    // may round differently: equal to a few ulps.
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(jet_b[i].normal[c].a, ref_b[i].normal[c], 1e-15);
    EXPECT_NEAR(jet_b[i].distance_mm.a, ref_b[i].distance_mm, 1e-14);
    for (int d = 0; d < 2; ++d) {
      double n_dot_dn = 0.0;
      for (int c = 0; c < 3; ++c) n_dot_dn += jet_b[i].normal[c].a * jet_b[i].normal[c].v[d];
      EXPECT_NEAR(n_dot_dn, 0.0, 1e-14);
    }
  }
  // A star plane depends on the crown angle but not on the pavilion angle.
  EXPECT_EQ(jet_b[9].distance_mm.v[1], 0.0);
  EXPECT_NE(jet_b[9].distance_mm.v[0], 0.0);
}
// The parameter formulas with Jets seeded on each catalogue value: every value part is the
// double formula's (bit for bit for lengths and angles; a per cent within an ulp, as Ceres
// divides a Jet by multiplying with the reciprocal) and the derivatives are the unit
// conversions (a degree is kRadPerDeg rad, a per cent 1/100 of the size). Which facets exist
// follows the layout values alone: a fit moving the culet to zero keeps the culet facet.
TEST(CutsTemplate, JetParameterFormulasAreTheDoubleOnes) {
  using V = RoundBrilliantValue;
  using Jet = ceres::Jet<double, V::kCount>;
  const Recorded recorded(
      cut("round_brilliant",
          {{"girdle_thickness_pct", 2.0}, {"girdle_facets", 32.0}, {"culet_pct", 1.5}}));
  const CutValues<double> plain_values = recorded.values();
  std::vector<Jet> jets;
  for (int i = 0; i < V::kCount; ++i) jets.emplace_back(plain_values.values[i], i);
  jets[V::kCuletPct] = Jet(0.0, V::kCuletPct);
  const RoundBrilliantParameters<Jet> b =
      round_brilliant_parameters(CutValues<Jet>{jets.data(), plain_values.layout});
  const RoundBrilliantParameters<double> plain_b = round_brilliant_parameters(plain_values);
  const auto expect_converted = [](const Jet& jet, double plain, int index, double per_unit) {
    if (per_unit == 0.01) {
      EXPECT_DOUBLE_EQ(jet.a, plain) << index;
    } else {
      EXPECT_EQ(jet.a, plain) << index;
    }
    for (int i = 0; i < V::kCount; ++i) EXPECT_EQ(jet.v[i], i == index ? per_unit : 0.0) << index;
  };
  expect_converted(b.girdle_diameter_mm, plain_b.girdle_diameter_mm, V::kGirdleDiameterMm, 1.0);
  expect_converted(b.crown_angle_rad, plain_b.crown_angle_rad, V::kCrownAngleDeg, kRadPerDeg);
  expect_converted(b.pavilion_angle_rad, plain_b.pavilion_angle_rad, V::kPavilionAngleDeg,
                   kRadPerDeg);
  expect_converted(b.table_fraction, plain_b.table_fraction, V::kTablePct, 0.01);
  expect_converted(b.star_length_fraction, plain_b.star_length_fraction, V::kStarLengthPct, 0.01);
  expect_converted(b.lower_girdle_fraction, plain_b.lower_girdle_fraction, V::kLowerGirdlePct,
                   0.01);
  expect_converted(b.girdle_thickness_fraction, plain_b.girdle_thickness_fraction,
                   V::kGirdleThicknessPct, 0.01);
  EXPECT_EQ(b.culet_fraction.a, 0.0);
  EXPECT_EQ(b.girdle_facets, 32);
  EXPECT_TRUE(b.with_culet);

  using S = StepCutValue;
  for (const char* type : {"chaton", "square"}) {
    SCOPED_TRACE(type);
    const RegularOutline outline = std::string(type) == "chaton" ? kChatonOutline : kSquareOutline;
    const Recorded step(cut(type, {{"girdle_thickness_pct", 2.5}, {"culet_pct", 4.0}}));
    std::vector<Jet> step_jets;
    for (int i = 0; i < S::kCount; ++i) step_jets.emplace_back(step.values().values[i], i);
    step_jets[S::kGirdleThicknessPct] = Jet(0.0, S::kGirdleThicknessPct);
    const StepCutParameters<Jet> p =
        step_cut_parameters(outline, CutValues<Jet>{step_jets.data(), step.values().layout});
    const StepCutParameters<double> plain = step_cut_parameters(outline, step.values());
    expect_converted(p.size_mm, plain.size_mm, S::kSizeMm, 1.0);
    expect_converted(p.crown_angle_rad, plain.crown_angle_rad, S::kCrownAngleDeg, kRadPerDeg);
    expect_converted(p.pavilion_angle_rad, plain.pavilion_angle_rad, S::kPavilionAngleDeg,
                     kRadPerDeg);
    expect_converted(p.table_fraction, plain.table_fraction, S::kTablePct, 0.01);
    expect_converted(p.culet_fraction, plain.culet_fraction, S::kCuletPct, 0.01);
    EXPECT_EQ(p.girdle_thickness_fraction.a, 0.0);
    EXPECT_TRUE(p.with_girdle);
    EXPECT_TRUE(p.with_culet);
    EXPECT_EQ(p.outline.sides, plain.outline.sides);
  }
}
#endif

}  // namespace
}  // namespace facetlab::forward
