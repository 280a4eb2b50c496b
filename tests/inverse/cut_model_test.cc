#include "inverse/cut_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <string>

#include "forward/cuts.h"
#include "forward/gemcad_asc.h"
#include "inverse/cut_fit.h"
#include "inverse/cut_trace_cost.h"
#include "inverse/fit_problem.h"
#include "tests/inverse/fit_fixtures.h"
#include "util/error.h"

namespace facetlab::inverse {
namespace {

using testing::lab_rig;
using testing::tilted_pose;

const forward::Material& glass() {
  static const forward::Material material = *forward::named_material("lead_crystal");
  return material;
}

// The model's planes are make_cut's facets, for every optional facet set: its order, its
// girdle and culet switches and its unit conversions are make_cut's.
TEST(CutModel, PlanesAreTheCutsFacets) {
  const std::vector<std::pair<std::string, std::map<std::string, double>>> cuts = {
      {"chaton", {}},
      {"chaton", {{"girdle_thickness_pct", 3.0}, {"culet_pct", 4.0}, {"table_pct", 47.0}}},
      {"round_brilliant", {}},
      {"round_brilliant",
       {{"girdle_thickness_pct", 2.5}, {"girdle_facets", 32}, {"culet_pct", 2.0}}},
  };
  for (const auto& [type, parameters] : cuts) {
    const forward::Stone stone = forward::make_cut(type, parameters, glass());
    const CutModel model = cut_model_of(stone, ReconstructOptions{});
    const std::vector<forward::Plane<double>> planes = model.planes(model.cad_values);
    ASSERT_EQ(planes.size(), stone.facets.size()) << type;
    for (std::size_t i = 0; i < planes.size(); ++i) {
      EXPECT_LT((planes[i].normal - stone.facets[i].normal_in_stone).norm(), 1e-12);
      EXPECT_NEAR(planes[i].distance_mm, stone.facets[i].distance_mm, 1e-12);
    }
  }
}

// Which values are fitted, and their priors: an angle has the facet normal's sigma, a
// percentage of D the facet distance's share of D, a length the distance's; a girdle or
// culet that does not exist is not fitted (moving it off zero would add facets), nor the
// girdle facet count.
TEST(CutModel, FitsTheContinuousParametersOfTheFacetsThatExist) {
  ReconstructOptions options;
  options.prior.facet_normal_deg = 0.7;
  options.prior.facet_distance_mm = 0.04;
  const forward::Stone brilliant =
      forward::make_cut("round_brilliant", {{"girdle_diameter_mm", 8.0}}, glass());
  const CutModel model = cut_model_of(brilliant, options);
  const std::vector<std::string> expected = {"girdle_diameter_mm", "crown_angle_deg",
                                             "pavilion_angle_deg", "table_pct",
                                             "star_length_pct",    "lower_girdle_pct"};
  EXPECT_EQ(model.names, expected);
  EXPECT_DOUBLE_EQ(model.prior_sigmas[0], 0.04);
  EXPECT_DOUBLE_EQ(model.prior_sigmas[1], 0.7);
  EXPECT_DOUBLE_EQ(model.prior_sigmas[3], 100.0 * 0.04 / 8.0);
  options.fit_distances = false;  // --no-distances holds the lengths
  EXPECT_EQ(cut_model_of(brilliant, options).names.front(), "crown_angle_deg");
}

// The tier model names every tier once: a stone with two tiers of one group and slope, one
// facing up and one down (a "side" group of a flat plate), gets two distinct names.
TEST(CutModel, TierNamesAreDistinct) {
  forward::Stone plate = forward::make_cut("flat_square", {}, glass());
  for (forward::Facet& f : plate.facets) f.group = "side";
  const CutModel model = tier_model_of(plate, ReconstructOptions{});
  std::set<std::string> names(model.names.begin(), model.names.end());
  EXPECT_EQ(names.size(), model.names.size());
  EXPECT_EQ(model.names.size(), model.cad_values.size());
  EXPECT_EQ(model.tier_facets.size(), plate.facets.size());
}

TEST(CutModel, RefusesStonesItCannotFit) {
  const ReconstructOptions options;
  forward::Stone stone = forward::make_cut("chaton", {}, glass());
  forward::Stone no_cut = stone;
  no_cut.cut.reset();
  EXPECT_THROW(cut_model_of(no_cut, options), InputError);
  forward::Stone edited = stone;
  edited.facets[3].distance_mm += 1e-3;
  try {
    cut_model_of(edited, options);
    ADD_FAILURE() << "an edited stone was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("crown_3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(cut_model_of(forward::make_cut("square", {}, glass()), options), InputError);
}

// Only the cuts the model fits: any other type, unknown or from the catalogue, is refused in
// one line naming it and the cuts the model fits, never fitted as another cut.
TEST(CutModel, RefusesUnknownAndUnsupportedCutTypes) {
  for (const std::string type : {"emerald", "square", "prism"}) {
    try {
      fitted_cut_of(type);
      ADD_FAILURE() << type << " was accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()),
                "reconstruct --model cut: cut '" + type +
                    "' cannot be fitted by its parameters (chaton and round_brilliant can): use "
                    "--model facets");
    }
  }
  forward::Stone emerald = forward::make_cut("chaton", {}, glass());
  emerald.cut->type = "emerald";
  EXPECT_THROW(cut_model_of(emerald, ReconstructOptions{}), InputError);
  EXPECT_EQ(fitted_cut_of("chaton"), CutModel::Cut::kChaton);
  EXPECT_EQ(fitted_cut_of("round_brilliant"), CutModel::Cut::kRoundBrilliant);
}

// The cut cost is the free-facet cost evaluated on the cut's planes: same pixel for every
// beam of a chaton photo, and its derivative with respect to the crown angle is the
// free-facet cost's derivatives chained with d(plane)/d(crown angle), computed here by
// central differences of the planes.
TEST(CutModel, CostIsTheFacetCostOnTheCutsPlanes) {
  const rig::Rig rig = lab_rig();
  const forward::Stone stone = forward::make_cut("chaton", {{"girdle_diameter_mm", 8.0}}, glass());
  const CutModel model = cut_model_of(stone, ReconstructOptions{});
  const forward::StonePose pose = rig.stone_pose;
  const std::vector<PredictedBeam> beams = predict_traces(stone, pose, rig, PredictionOptions{});
  ASSERT_GT(beams.size(), 20u);
  FitParameters parameters = initial_parameters(stone, 1);
  std::vector<double> values = model.cad_values;
  const double n_stone = stone.material.index_at(rig.laser.wavelength_nm);
  const int crown = 1;  // crown_angle_deg
  ASSERT_EQ(model.names[crown], "crown_angle_deg");
  int checked = 0;
  for (std::size_t b = 0; b < beams.size(); b += 5) {
    const TracePositionCost facet_cost(&rig, seat_base_rotation(rig, 0.0), beams[b],
                                       Eigen::Vector2d::Zero(), 1.0, n_stone);
    const CutPositionCost cut_cost(facet_cost, &model);
    std::vector<double*> value_blocks;
    for (double& v : values) value_blocks.push_back(&v);
    const std::vector<double*> cut_blocks =
        tied_model_blocks(value_blocks, blocks_of(&parameters), 0);
    double cut_px[2], facet_px[2];
    ASSERT_TRUE(cut_cost(cut_blocks.data(), cut_px));
    const std::vector<double*> facet_blocks =
        position_blocks(facet_cost, blocks_of(&parameters), 0);
    ASSERT_TRUE(facet_cost(facet_blocks.data(), facet_px));
    EXPECT_NEAR(cut_px[0], facet_px[0], 1e-9);
    EXPECT_NEAR(cut_px[1], facet_px[1], 1e-9);

    // d(pixel)/d(crown angle): Ceres' autodiff of the cut cost against a brute-force
    // re-evaluation of the free-facet cost on the planes of a moved crown angle.
    std::unique_ptr<ceres::CostFunction> function(CutPositionCost::Create(cut_cost));
    std::vector<std::vector<double>> jacobian_storage;
    std::vector<double*> jacobians;
    for (int size : function->parameter_block_sizes()) {
      jacobian_storage.emplace_back(2 * size);
      jacobians.push_back(jacobian_storage.back().data());
    }
    double residuals[2];
    ASSERT_TRUE(function->Evaluate(cut_blocks.data(), residuals, jacobians.data()));
    const double step_deg = 1e-4;
    auto facet_pixel_at = [&](double crown_deg) {
      std::vector<double> moved = model.cad_values;
      moved[crown] = crown_deg;
      FitParameters p = parameters;
      set_facets_from_cut(model, moved, &p);
      double px[2] = {0, 0};  // stays 0 if the trace fails, which fails the test
      EXPECT_TRUE(facet_cost(position_blocks(facet_cost, blocks_of(&p), 0).data(), px));
      return Eigen::Vector2d(px[0], px[1]);
    };
    const double c0 = model.cad_values[crown];
    const Eigen::Vector2d numeric =
        (facet_pixel_at(c0 + step_deg) - facet_pixel_at(c0 - step_deg)) / (2 * step_deg);
    EXPECT_NEAR(jacobian_storage[crown][0], numeric.x(), 1e-4 * (1 + numeric.norm()));
    EXPECT_NEAR(jacobian_storage[crown][1], numeric.y(), 1e-4 * (1 + numeric.norm()));
    ++checked;
  }
  EXPECT_GT(checked, 4);
}

// A cut value the photo does not determine well enough is held at the CAD with the CAD's
// uncertainty. With determined_ratio 0.2 the chaton's table (sigma ~0.27 % against a
// 0.625 % prior) and girdle diameter (~16 um against 50 um) count as not determined; the
// angles (sigma < 0.001 deg against 1 deg) still are. Release only: 25 s under the
// sanitizers, where ChatonCutParametersFromOnePhoto runs the same fit.
TEST(CutModelFitReleaseOnly, HeldCutValuesStayAtTheCadWithTheirPriorSigma) {
  const rig::Rig rig = lab_rig();
  const forward::Stone cad = testing::chaton_8mm();
  const forward::Stone truth = forward::make_cut(
      "chaton", {{"girdle_diameter_mm", 8.0}, {"crown_angle_deg", 40.2}, {"table_pct", 50.5}},
      cad.material);
  const testing::SyntheticPhoto photo =
      testing::synthetic_photo(truth, rig.stone_pose, rig, 0.1, 0.3, 0.3, 3);
  ReconstructOptions options;
  options.model = StoneModel::kCut;
  options.determined_ratio = 0.2;
  const ReconstructResult fit = reconstruct(cad, {photo.observation}, options);
  std::map<std::string, FittedParameter> cut;
  for (const FittedParameter& p : fit.parameters)
    if (p.name.rfind("cut.", 0) == 0) cut[p.name.substr(4)] = p;
  ASSERT_EQ(cut.size(), 4u);
  for (const char* held : {"table_pct", "girdle_diameter_mm"}) {
    EXPECT_FALSE(cut[held].determined) << held;
    EXPECT_EQ(cut[held].sigma, cut[held].prior_sigma) << held;
    EXPECT_EQ(cut[held].value, cad.cut->parameters.at(held)) << held;
  }
  EXPECT_TRUE(cut["crown_angle_deg"].determined);
  EXPECT_NEAR(cut["crown_angle_deg"].value, 40.2, 3.5 * cut["crown_angle_deg"].sigma);
}

// The cut model's fit of a synthetic photo of `truth` (0.1 px noise, 30 % missing, 30 %
// spurious) at `pose`.
ReconstructResult fit_cut(const forward::Stone& cad, const forward::Stone& truth,
                          const forward::StonePose& pose, unsigned seed) {
  const testing::SyntheticPhoto photo =
      testing::synthetic_photo(truth, pose, lab_rig(), 0.1, 0.3, 0.3, seed);
  ReconstructOptions options;
  options.model = StoneModel::kCut;
  return reconstruct(cad, {photo.observation}, options);
}

// The tier model fits any stone, one without cut parameters too: a chaton whose crown is
// 0.3 deg steeper and whose pavilion is 0.2 deg flatter than the CAD's (which the tiers
// express exactly: each tier turns as a whole and moves by one distance), fitted from a
// CAD stripped of its cut parameters. Every facet within 0.02 deg; the crown's and
// pavilion's slope changes within 3.5 of their sigmas of +0.3 and -0.2 deg. Release only:
// 23 s under the sanitizers, whose pass covers the same code with
// FacetTiers.ChatonTiersAndTheirSlopeChange (the tier planes),
// CutModel.CostIsTheFacetCostOnTheCutsPlanes (a model's cost through Jets) and
// CutModelFit.ChatonCutParametersFromOnePhoto (a model's solve).
TEST(CutModelFitReleaseOnly, TiersOfAStoneWithoutCutParameters) {
  const rig::Rig rig = lab_rig();
  forward::Stone cad = testing::chaton_8mm();
  cad.cut.reset();
  const forward::Stone truth = forward::make_cut(
      "chaton",
      {{"girdle_diameter_mm", 8.0}, {"crown_angle_deg", 40.3}, {"pavilion_angle_deg", 42.8}},
      cad.material);
  const forward::StonePose pose = tilted_pose(rig, 0.3, 20.0, Eigen::Vector3d(0.03, 0.0, 0.0));
  const testing::SyntheticPhoto photo =
      testing::synthetic_photo(truth, pose, rig, 0.1, 0.3, 0.3, 4);
  ReconstructOptions options;
  options.model = StoneModel::kTiers;
  const ReconstructResult fit = reconstruct(cad, {photo.observation}, options);
  EXPECT_LT(testing::worst_rig_normal_error_deg(fit, truth, pose), 0.02);
  std::map<std::string, FittedParameter> tier;
  for (const FittedParameter& p : fit.parameters)
    if (p.name.rfind("tier.", 0) == 0) tier[p.name.substr(5)] = p;
  // table (distance), crown and pavilion (slope and distance).
  ASSERT_EQ(tier.size(), 5u);
  const FittedParameter& crown = tier["crown_40.00deg.slope_dev_deg"];
  const FittedParameter& pavilion = tier["pavilion_43.00deg.slope_dev_deg"];
  EXPECT_NEAR(crown.value, 0.3, 3.5 * crown.sigma);
  EXPECT_NEAR(pavilion.value, -0.2, 3.5 * pavilion.sigma);
  EXPECT_LT(crown.sigma, 0.01);
  EXPECT_FALSE(fit.fitted.cut.has_value());
}

// Every fitted cut value within 3.5 of its own sigma of the truth; how many there are.
int expect_cut_values_near(const ReconstructResult& fit,
                           const std::map<std::string, double>& true_cut) {
  int values = 0;
  for (const FittedParameter& p : fit.parameters) {
    if (p.name.rfind("cut.", 0) != 0) continue;
    const std::string name = p.name.substr(4);
    ++values;
    EXPECT_DOUBLE_EQ(fit.fitted.cut->parameters.at(name), p.value) << name;
    EXPECT_TRUE(p.determined) << name;
    EXPECT_LT(std::abs(p.value - true_cut.at(name)), 3.5 * p.sigma)
        << name << " = " << p.value << " +- " << p.sigma;
  }
  return values;
}

// The chaton target (every facet within 0.02 deg) with the cut model: a chaton cut true to its
// design but not to the CAD's numbers (crown and pavilion angles off by 0.35 and 0.3 deg, table and
// girdle diameter by 1.2 % and 30 um), tilted 0.4 deg and 45 um off-centre on its seat, 30 %
// missing and 30 % spurious traces. Every cut value comes back within 3.5 of its own sigma
// (the girdle diameter too: sigma ~16 um against the 50 um prior) and every facet normal
// within 0.02 deg, in the rig frame.
TEST(CutModelFit, ChatonCutParametersFromOnePhoto) {
  const rig::Rig rig = lab_rig();
  const forward::Stone cad = testing::chaton_8mm();
  const std::map<std::string, double> true_cut = testing::chaton_off_cad_cut();
  const forward::Stone truth = forward::make_cut("chaton", true_cut, cad.material);
  const forward::StonePose pose = tilted_pose(rig, 0.4, 130.0, Eigen::Vector3d(0.04, 0.02, 0.0));
  const ReconstructResult fit = fit_cut(cad, truth, pose, 8);
  EXPECT_LT(testing::worst_rig_normal_error_deg(fit, truth, pose), 0.02);
  ASSERT_TRUE(fit.fitted.cut.has_value());
  EXPECT_EQ(expect_cut_values_near(fit, true_cut), 4);
}

// The round brilliant's target (every facet within 0.05 deg) from one photo, when the stone
// is cut true to a design that is not the CAD's: crown +0.4 deg, pavilion -0.25 deg, table
// -1 %, star +2 %, lower half -1.5 %, girdle +30 um. Six cut values instead of 228 facet
// numbers: the first round's matches, wrong for a few facets with free facets
// (docs/reconstruction.md), cannot bend six values away from the truth.
TEST(CutModelFitReleaseOnly, BrilliantCutParametersFromOnePhoto) {
  const rig::Rig rig = lab_rig();
  const forward::Stone cad = testing::brilliant_8mm();
  const std::map<std::string, double> true_cut = testing::brilliant_off_cad_cut();
  const forward::Stone truth = forward::make_cut("round_brilliant", true_cut, cad.material);
  const forward::StonePose pose = tilted_pose(rig, 0.4, 130.0, Eigen::Vector3d(0.04, 0.02, 0.0));
  const ReconstructResult fit = fit_cut(cad, truth, pose, 9);
  EXPECT_LT(testing::worst_rig_normal_error_deg(fit, truth, pose), 0.05);
  ASSERT_TRUE(fit.fitted.cut.has_value());
  EXPECT_EQ(expect_cut_values_near(fit, true_cut), 6);
}

// A brilliant off its CAD as a whole (the cut values of the test above) and facet by facet
// (each facet of that cut turned by up to 0.1 deg, distances moved by up to 10 um). From
// the CAD, free facets land 0.6-0.8 deg off (every crown facet starts 0.4 deg away); the
// cut alone cannot express the facets' own errors; cut+facets fits the cut and then every
// facet from there: the target, 0.05 deg on every facet, is met (docs/reconstruction.md).
TEST(CutModelFitReleaseOnly, BrilliantOffItsCutAsAWholeAndFacetByFacet) {
  const rig::Rig rig = lab_rig();
  const forward::Stone cad = testing::brilliant_8mm();
  const forward::Stone design =
      forward::make_cut("round_brilliant", testing::brilliant_off_cad_cut(), cad.material);
  const forward::Stone truth = testing::perturbed(design, 0.1, 0.01, 3);
  const forward::StonePose pose = tilted_pose(rig, 0.4, 150.0, Eigen::Vector3d(0.04, 0.02, 0.0));
  const testing::SyntheticPhoto photo =
      testing::synthetic_photo(truth, pose, rig, 0.1, 0.3, 0.3, 3);
  ReconstructOptions options;
  options.model = StoneModel::kCutThenFacets;
  const ReconstructResult fit = reconstruct(cad, {photo.observation}, options);
  EXPECT_LT(testing::worst_rig_normal_error_deg(fit, truth, pose), 0.05);
  EXPECT_GT(fit.matched, 0.8 * photo.true_traces);
  EXPECT_NE(fit.log.front().find("cut stage: "), std::string::npos) << fit.log.front();
}

}  // namespace
}  // namespace facetlab::inverse
