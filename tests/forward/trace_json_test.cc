#include "forward/trace_json.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "forward/scene_json.h"
#include "util/json_access.h"

namespace facetlab::forward {
namespace {

using nlohmann::json;

// Two exit beams by hand: one that went in, was reflected inside and left through the
// table onto the screen; one reflected off the table that went through the laser hole.
TraceResult hand_built_result() {
  TraceResult result;
  result.facet_names = {"table", "crown_1", "pavilion_1"};
  result.beams_created = 42;
  result.stopped_by_beam_limit = true;
  result.polarisation = true;
  result.absorption = true;
  result.dispersion = false;
  result.energy.input_w = 1.0;
  result.energy.exited_w = 0.5;
  result.energy.absorbed_w = 0.25;
  result.energy.untraced_w = 0.125;
  result.energy.missed_w = 0.0625;  // sum 0.9375: 1/16 unaccounted

  ExitBeam inner;
  inner.input_beam = 0;
  inner.wavelength_nm = 632.8;
  inner.direction_in_rig = Eigen::Vector3d(0.6, 0, 0.8);
  inner.s_axis_in_rig = Eigen::Vector3d(0, 1, 0);
  inner.stokes_w = Eigen::Vector4d(0.5, 0.1, -0.2, 0.3);
  inner.flux_w = 0.5;
  inner.area_mm2 = 2.5;
  inner.centroid_in_rig = Eigen::Vector3d(0.1, 0.2, 1.5);
  inner.cross_section_in_rig = {{0, 0, 1.5}, {1, 0, 1.5}, {0, 1, 1.5}};
  inner.path = {1, 2, 0};
  inner.events = "TRT";
  inner.depth = 3;
  inner.edges = {{0, 1}, {1, 2}};
  ScreenTrace trace;
  trace.polygon_in_rig = {{60, 0, 100}, {61, 0, 100}, {60, 1, 100}};
  trace.centroid_in_rig = Eigen::Vector3d(60.25, 0.5, 100);
  trace.area_mm2 = 0.5;
  trace.irradiance_w_per_mm2 = 1.0;  // flux / area
  inner.screen = trace;
  inner.tree_node = 7;
  result.exit_beams.push_back(inner);

  ExitBeam reflected;
  reflected.direction_in_rig = Eigen::Vector3d(0, 0, 1);
  reflected.stokes_w = Eigen::Vector4d(0.04, 0, 0, 0);
  reflected.flux_w = 0.04;
  reflected.path = {0};
  reflected.events = "R";
  reflected.depth = 1;
  result.exit_beams.push_back(reflected);
  return result;
}

Scene small_scene() {
  Scene scene;
  SceneBeam beam;
  beam.radius_mm = 1.0;
  beam.center_in_rig = Eigen::Vector3d(0, 0, 10);
  scene.beams.push_back(beam);
  scene.model.edges = EdgeModel::kAnalytic;
  return scene;
}

TEST(TraceJson, ContractKeysAndFacetNames) {
  // Through text, as a script would read it.
  const json doc = json::parse(dump_json(traces_to_json(hand_built_result(), small_scene())));
  EXPECT_EQ(doc["format"], "facetlab.traces/1");
  EXPECT_EQ(doc["model"]["polarisation"], true);
  EXPECT_EQ(doc["model"]["absorption"], true);
  EXPECT_EQ(doc["model"]["dispersion"], false);
  EXPECT_EQ(doc["model"]["edges"], "analytic");
  EXPECT_EQ(doc["beams_created"], 42);
  EXPECT_EQ(doc["stopped_by_beam_limit"], true);

  const json& energy = doc["energy"];
  EXPECT_EQ(energy["input_W"], 1.0);
  EXPECT_EQ(energy["exited_W"], 0.5);
  EXPECT_EQ(energy["absorbed_W"], 0.25);
  EXPECT_EQ(energy["untraced_W"], 0.125);
  EXPECT_EQ(energy["missed_W"], 0.0625);
  EXPECT_EQ(energy["relative_error"], 0.0625);  // |1 - 0.9375| / 1, exact in binary

  ASSERT_EQ(doc["exit_beams"].size(), 2u);
  const json& a = doc["exit_beams"][0];
  EXPECT_EQ(a["direction"], json::array({0.6, 0.0, 0.8}));
  EXPECT_EQ(a["flux_W"], 0.5);
  EXPECT_EQ(a["stokes_W"], json::array({0.5, 0.1, -0.2, 0.3}));
  EXPECT_EQ(a["area_mm2"], 2.5);
  EXPECT_EQ(a["path"], json::array({"crown_1", "pavilion_1", "table"}));
  EXPECT_EQ(a["events"], "TRT");
  EXPECT_EQ(a["screen_hit"], json::array({60.25, 0.5, 100.0}));
  EXPECT_EQ(a["protrusions"], json::array());
  EXPECT_EQ(a["edges"], json::parse(R"([["table", "crown_1"], ["crown_1", "pavilion_1"]])"));
  EXPECT_EQ(a["wavelength_nm"], 632.8);
  EXPECT_EQ(a["depth"], 3);
  EXPECT_EQ(a["exit_facet"], "table");
  EXPECT_EQ(a["input_beam"], 0);
  EXPECT_EQ(a["s_axis"], json::array({0.0, 1.0, 0.0}));
  EXPECT_EQ(a["centroid"], json::array({0.1, 0.2, 1.5}));
  EXPECT_EQ(a["cross_section"].size(), 3u);
  EXPECT_EQ(a["screen"]["polygon"][1], json::array({61.0, 0.0, 100.0}));
  EXPECT_EQ(a["screen"]["area_mm2"], 0.5);
  EXPECT_EQ(a["screen"]["irradiance_W_per_mm2"], 1.0);
  EXPECT_EQ(a["tree_node"], 7);

  const json& b = doc["exit_beams"][1];
  EXPECT_TRUE(b["screen_hit"].is_null());
  EXPECT_FALSE(b.contains("screen"));
  EXPECT_FALSE(b.contains("tree_node"));
  EXPECT_EQ(b["path"], json::array({"table"}));
  EXPECT_EQ(b["exit_facet"], "table");
  EXPECT_EQ(b["events"], "R");
  EXPECT_EQ(b["edges"], json::array());

  // The scene traced is embedded and reads back.
  EXPECT_EQ(scene_from_json(doc["scene"], "traces.json").model.edges, EdgeModel::kAnalytic);
}

TEST(TraceJson, NumbersSurviveTextBitForBit) {
  TraceResult result = hand_built_result();
  result.exit_beams[0].flux_w = 1.0 / 3.0;
  result.exit_beams[0].direction_in_rig = Eigen::Vector3d(1, 2, 3).normalized();
  const json doc = json::parse(dump_json(traces_to_json(result, small_scene())));
  EXPECT_EQ(doc["exit_beams"][0]["flux_W"].get<double>(), 1.0 / 3.0);
  EXPECT_EQ(doc["exit_beams"][0]["direction"][2].get<double>(),
            Eigen::Vector3d(1, 2, 3).normalized().z());
}

TEST(TraceJson, EmptyResultAndBadFacetIndex) {
  TraceResult empty;
  const json doc = traces_to_json(empty, small_scene());
  EXPECT_TRUE(doc["exit_beams"].is_array());
  EXPECT_EQ(doc["exit_beams"].size(), 0u);
  EXPECT_EQ(doc["energy"]["relative_error"], 0.0);  // no input: defined as 0

  TraceResult bad = hand_built_result();
  bad.exit_beams[0].path.push_back(3);  // only 3 facet names
  EXPECT_THROW(traces_to_json(bad, small_scene()), std::out_of_range);
  bad = hand_built_result();
  bad.exit_beams[0].edges.push_back({-1, 0});
  EXPECT_THROW(traces_to_json(bad, small_scene()), std::out_of_range);
}

TEST(TraceJson, BeamTreeNodes) {
  BeamTree tree;
  BeamTreeNode root;
  root.is_input = true;
  root.depth = 1;
  root.direction_in_stone = Eigen::Vector3d(0, 0, -1);
  root.stokes_w = Eigen::Vector4d(1, 0, 0, 0);
  root.area_mm2 = 3.0;
  tree.nodes.push_back(root);
  BeamTreeNode inside;
  inside.parent = 0;
  inside.edge = 'T';
  inside.facet = 1;
  inside.depth = 2;
  inside.is_exit = false;
  inside.direction_in_stone = Eigen::Vector3d(0, 0.6, -0.8);
  inside.stokes_w = Eigen::Vector4d(0.96, 0.01, 0, 0);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) inside.mueller(i, j) = 10 * i + j;  // row i, column j
  }
  inside.area_mm2 = 2.0;
  tree.nodes.push_back(inside);
  BeamTreeNode out = inside;
  out.parent = 1;
  out.edge = 'R';
  out.facet = 0;
  out.depth = 3;
  out.is_exit = true;
  tree.nodes.push_back(out);

  const json doc = tree_to_json(tree, {"table", "crown_1"});
  EXPECT_EQ(doc["format"], "facetlab.beamtree/1");
  ASSERT_EQ(doc["nodes"].size(), 3u);
  const json& r = doc["nodes"][0];
  EXPECT_TRUE(r["parent"].is_null());
  EXPECT_TRUE(r["edge"].is_null());
  EXPECT_TRUE(r["facet"].is_null());
  EXPECT_EQ(r["is_input"], true);
  EXPECT_EQ(r["depth"], 1);
  EXPECT_EQ(r["area_mm2"], 3.0);
  const json& t = doc["nodes"][1];
  EXPECT_EQ(t["index"], 1);
  EXPECT_EQ(t["parent"], 0);
  EXPECT_EQ(t["edge"], "T");
  EXPECT_EQ(t["facet"], "crown_1");
  EXPECT_EQ(t["depth"], 2);
  EXPECT_EQ(t["is_exit"], false);
  EXPECT_EQ(t["direction_in_stone"], json::array({0.0, 0.6, -0.8}));
  EXPECT_EQ(t["stokes_W"], json::array({0.96, 0.01, 0.0, 0.0}));
  EXPECT_EQ(t["mueller"][1], json::array({10.0, 11.0, 12.0, 13.0}));  // rows
  EXPECT_EQ(t["mueller"][3][0], 30.0);
  EXPECT_EQ(doc["nodes"][2]["edge"], "R");
  EXPECT_EQ(doc["nodes"][2]["facet"], "table");
  EXPECT_EQ(doc["nodes"][2]["is_exit"], true);
  EXPECT_THROW(tree_to_json(tree, {"table"}), std::out_of_range);
}

}  // namespace
}  // namespace facetlab::forward
