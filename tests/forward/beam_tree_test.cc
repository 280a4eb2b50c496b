#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "forward/cuts.h"
#include "forward/tracer.h"

namespace facetlab::forward {
namespace {

TraceResult traced_chaton_tree(double beta_per_mm) {
  Material glass;
  glass.refractive_index.constant = 1.6;
  glass.absorption.constant_per_mm = beta_per_mm;
  const Stone chaton = make_cut("chaton", {}, glass);
  Scene scene;
  SceneBeam beam;
  beam.direction_in_rig = Eigen::Vector3d(0.1, 0.05, -1).normalized();
  beam.radius_mm = 1.2;
  beam.center_in_rig = Eigen::Vector3d(0.3, -0.2, 0);
  beam.stokes_w_per_mm2 = Eigen::Vector4d(1, 0.5, 0, 0.5);
  scene.beams.push_back(beam);
  scene.limits.max_depth = 8;
  scene.limits.min_flux_rel = 1e-8;
  TraceOptions options;
  options.record_tree = true;
  return trace_scene(chaton, scene, options);
}

// The layer invariants of the beam graph, thesis eq. 6.3-6.7.
TEST(BeamTree, LayerInvariants) {
  const TraceResult r = traced_chaton_tree(0.0);
  ASSERT_TRUE(r.tree.has_value());
  const auto& nodes = r.tree->nodes;
  ASSERT_GT(nodes.size(), 50u);
  int exits = 0;
  for (const auto& node : nodes) {
    if (node.parent < 0) {
      EXPECT_TRUE(node.is_input);
      EXPECT_EQ(node.depth, 1);  // the root has depth 1
      continue;
    }
    const auto& parent = nodes[node.parent];
    EXPECT_EQ(node.depth, parent.depth + 1);
    const int edge_depth = parent.depth;
    if (edge_depth % 2 == 1) {
      EXPECT_EQ(node.edge, 'S') << "eq. 6.3";
    }
    if (edge_depth % 2 == 0) {
      EXPECT_TRUE(node.edge == 'R' || node.edge == 'T') << "eq. 6.4";
    }
    if (node.is_exit) {
      ++exits;
      if (node.depth == 3) {
        EXPECT_EQ(node.edge, 'R') << "eq. 6.5";
      }
      if (node.depth > 3) {
        EXPECT_EQ(node.depth % 2, 1);
        EXPECT_EQ(node.edge, 'T') << "eq. 6.6";
      }
    }
    if (node.depth % 2 == 0) {
      EXPECT_FALSE(node.is_exit) << "eq. 6.7";
    }
  }
  EXPECT_EQ(exits, static_cast<int>(r.exit_beams.size()));
  for (const auto& e : r.exit_beams) EXPECT_TRUE(nodes[e.tree_node].is_exit);
}

// Radiometry along the tree (eq. 6.8-6.9): a split is the identity on irradiance (flux per
// area), an interaction multiplies the Stokes flux by its Mueller matrix.
TEST(BeamTree, StokesVectorsFollowTheMuellerProducts) {
  const TraceResult r = traced_chaton_tree(0.0);
  const auto& nodes = r.tree->nodes;
  for (const auto& node : nodes) {
    if (node.parent < 0) continue;
    const auto& parent = nodes[node.parent];
    const double scale = parent.stokes_w.norm() + 1e-300;
    if (node.edge == 'S') {
      const Eigen::Vector4d expected = parent.stokes_w * (node.area_mm2 / parent.area_mm2);
      EXPECT_LT((node.stokes_w - expected).norm(), 1e-12 * scale);
    } else {
      EXPECT_LT((node.stokes_w - node.mueller * parent.stokes_w).norm(), 1e-12 * scale);
    }
  }
}

// The tree's leaves carry exactly the exit beams' Stokes vectors, absorbing stone or not.
TEST(BeamTree, LeavesAreTheExitBeams) {
  for (double beta : {0.0, 0.5}) {
    const TraceResult r = traced_chaton_tree(beta);
    for (const auto& e : r.exit_beams) {
      EXPECT_EQ((r.tree->nodes[e.tree_node].stokes_w - e.stokes_w).norm(), 0.0);
    }
  }
}

}  // namespace
}  // namespace facetlab::forward
