#include "forward/tracer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <random>

#include "forward/cuts.h"
#include "forward/material.h"
#include "forward/optics/stokes_frame.h"

namespace facetlab::forward {
namespace {

Stone random_stone(std::mt19937& rng, double n, double beta_per_mm) {
  std::normal_distribution<double> gauss;
  std::uniform_real_distribution<double> distance(0.8, 1.2);
  Stone s;
  s.material.refractive_index.constant = n;
  s.material.absorption.constant_per_mm = beta_per_mm;
  // Start from a cube so that every random stone is bounded, then cut it at random.
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {1, -1}) {
      Eigen::Vector3d normal = Eigen::Vector3d::Zero();
      normal[axis] = sign;
      s.facets.push_back({"c" + std::to_string(s.facets.size()), "side", normal, 1.3});
    }
  }
  for (int k = 0; k < 14; ++k) {
    s.facets.push_back({"r" + std::to_string(k), "side",
                        Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized(),
                        distance(rng)});
  }
  return s;
}

Scene one_beam_scene(const Eigen::Vector3d& direction, double radius_mm,
                     const Eigen::Vector4d& stokes) {
  Scene scene;
  SceneBeam beam;
  beam.direction_in_rig = direction.normalized();
  beam.center_in_rig = Eigen::Vector3d::Zero();
  beam.radius_mm = radius_mm;
  beam.stokes_w_per_mm2 = stokes;
  scene.beams.push_back(beam);
  scene.limits.max_depth = 12;
  scene.limits.min_flux_rel = 1e-7;
  return scene;
}

// Conservation of energy (ARCHITECTURE "energy is bookkeeping"): for random stones, beams
// and indices, input = exited + absorbed + untraced + missed.
TEST(Tracer, EnergyBalanceForRandomStones) {
  std::mt19937 rng(3);
  std::normal_distribution<double> gauss;
  std::uniform_real_distribution<double> index(1.0001, 2.7);
  for (int trial = 0; trial < 24; ++trial) {
    const double beta = trial % 3 == 0 ? 0.0 : (trial % 3 == 1 ? 0.3 : 1000.0);
    const Stone stone = random_stone(rng, index(rng), beta);
    const Eigen::Vector3d direction(gauss(rng), gauss(rng), gauss(rng));
    Scene scene = one_beam_scene(direction, 1.5, Eigen::Vector4d(1.0, 0.3, -0.2, 0.5));
    const TraceResult r = trace_scene(stone, scene);
    EXPECT_LT(r.energy.relative_error(), 1e-12) << "trial " << trial;
    EXPECT_GT(r.energy.missed_w, 0.0);  // the 1.5 mm beam is wider than parts of the stone
    EXPECT_GT(r.exit_beams.size(), 1u);
    if (beta == 0.0) {
      EXPECT_EQ(r.energy.absorbed_w, 0.0);
    }
    if (beta == 1000.0) {
      // At 1000/mm light survives only within ~1 um of the edges, where paths are short: of
      // a ~1 mm beam that is a fraction ~ perimeter x 1e-3 mm / area of the light inside.
      double inner_w = 0.0;
      for (const auto& e : r.exit_beams) inner_w += e.events == "R" ? 0.0 : e.flux_w;
      EXPECT_LT(inner_w, 0.02 * (r.energy.input_w - r.energy.missed_w));
      EXPECT_GT(r.energy.absorbed_w, 0.5 * (r.energy.input_w - r.energy.missed_w));
    }
    for (const auto& e : r.exit_beams) {
      EXPECT_NEAR(e.direction_in_rig.norm(), 1.0, 1e-12);
      EXPECT_GE(e.flux_w, 0.0);
      EXPECT_LE(e.stokes_w.tail<3>().norm(),
                e.flux_w * (1 + 1e-9) + 1e-300);  // degree of polarisation <= 1
    }
  }
}

// A single ray traced on its own, with the same optics (no clipping): its exit events.
struct RayExit {
  std::vector<int> path;
  Eigen::Vector3d direction;
  double flux_w;
};

void trace_ray(const Stone& stone, const Eigen::Vector3d& origin, const Eigen::Vector3d& d,
               const Eigen::Vector3d& s_axis, const Eigen::Vector4d& stokes, double n,
               int max_depth, std::vector<RayExit>* exits) {
  // Entry: the front facet with the largest entry parameter t.
  double t_enter = -INFINITY, t_exit = INFINITY;
  int entry = -1;
  for (size_t i = 0; i < stone.facets.size(); ++i) {
    const auto& f = stone.facets[i];
    const double along = f.normal_in_stone.dot(d);
    const double t = (f.distance_mm - f.normal_in_stone.dot(origin)) / along;
    if (along < 0 && t > t_enter) {
      t_enter = t;
      entry = static_cast<int>(i);
    }
    if (along > 0) t_exit = std::min(t_exit, t);
  }
  if (entry < 0 || t_enter >= t_exit) return;  // misses the stone
  auto event =
      interact<double>(d, s_axis, stokes, stone.facets[entry].normal_in_stone, n, 1.0, false);
  exits->push_back({{entry}, event.reflected.direction, event.reflected.stokes[0]});
  Eigen::Vector3d p = origin + t_enter * d;
  Eigen::Vector3d dir = event.transmitted.direction, s = event.transmitted.s_axis;
  Eigen::Vector4d st = event.transmitted.stokes;
  std::vector<int> path = {entry};
  for (int depth = 1; depth < max_depth; ++depth) {
    double t_hit = INFINITY;
    int hit = -1;
    for (size_t i = 0; i < stone.facets.size(); ++i) {
      const auto& f = stone.facets[i];
      const double along = f.normal_in_stone.dot(dir);
      if (along <= 0 || static_cast<int>(i) == path.back()) continue;
      const double t = (f.distance_mm - f.normal_in_stone.dot(p)) / along;
      if (t < t_hit) {
        t_hit = t;
        hit = static_cast<int>(i);
      }
    }
    p += t_hit * dir;
    path.push_back(hit);
    auto inside = interact<double>(dir, s, st, stone.facets[hit].normal_in_stone, n, 1.0, true);
    if (!inside.total_reflection)
      exits->push_back({path, inside.transmitted.direction, inside.transmitted.stokes[0]});
    dir = inside.reflected.direction;
    s = inside.reflected.s_axis;
    st = inside.reflected.stokes;
  }
}

// The independent brute-force check of the tracer: rays sampled over the beam, each traced
// alone; grouped by facet path they must give the beam tracer's directions exactly and its
// per-path fluxes within the sampling error.
TEST(Tracer, AgreesWithBruteForceRays) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 3; ++trial) {
    const double n = 1.5 + 0.4 * trial;
    const Stone stone = random_stone(rng, n, 0.0);
    const Eigen::Vector3d d = Eigen::Vector3d(0.3, -0.2, -1.0).normalized();
    const double half_side = 0.6;  // a square beam, sampled on a grid
    Scene scene;
    SceneBeam beam;
    beam.direction_in_rig = d;
    const Eigen::Vector3d u = d.unitOrthogonal(), w = d.cross(u);
    for (auto [a, b] : std::vector<std::pair<double, double>>{{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
      beam.polygon_in_rig.push_back(half_side * (a * u + b * w));
    }
    beam.stokes_w_per_mm2 = Eigen::Vector4d(1, 0, 0, 0);
    beam.s_axis_in_rig = u;
    scene.beams.push_back(beam);
    const int depth = 5;
    scene.limits.max_depth = depth;
    scene.limits.min_flux_rel = 0.0;
    const TraceResult r = trace_scene(stone, scene);

    std::map<std::vector<int>, std::pair<double, Eigen::Vector3d>> beam_flux;
    for (const auto& e : r.exit_beams) {
      auto& entry = beam_flux[e.path];
      entry.first += e.flux_w;
      entry.second = e.direction_in_rig;
    }
    const int grid = 400;
    const double cell_area = std::pow(2 * half_side / grid, 2);
    std::map<std::vector<int>, double> ray_flux;
    std::vector<RayExit> exits;
    for (int i = 0; i < grid; ++i) {
      for (int j = 0; j < grid; ++j) {
        const double a = -half_side + (i + 0.5) * 2 * half_side / grid;
        const double b = -half_side + (j + 0.5) * 2 * half_side / grid;
        exits.clear();
        trace_ray(stone, a * u + b * w - 10.0 * d, d, u, Eigen::Vector4d(cell_area, 0, 0, 0), n,
                  depth, &exits);
        for (const auto& x : exits) {
          ray_flux[x.path] += x.flux_w;
          const auto found = beam_flux.find(x.path);
          ASSERT_NE(found, beam_flux.end()) << "a ray path the beam tracer does not have";
          EXPECT_LT((found->second.second - x.direction).norm(), 1e-12);
        }
      }
    }
    const double input = 4 * half_side * half_side;
    for (const auto& [path, flux] : ray_flux) {
      // Sampling error of a grid: about the boundary cells of the path's region, i.e. a
      // few cells' flux per unit of perimeter; 1e-3 of the input covers it generously.
      EXPECT_NEAR(flux, beam_flux[path].first, 2e-3 * input) << "path of " << path.size();
    }
  }
}

// An 8-fold chaton lit along its axis throws an 8-fold symmetric pattern.
TEST(Tracer, ChatonOnAxisIsEightFoldSymmetric) {
  Material glass;
  glass.refractive_index.constant = 1.55;
  const Stone chaton = make_cut("chaton", {}, glass);
  Scene scene = one_beam_scene(-Eigen::Vector3d::UnitZ(), 10.0, Eigen::Vector4d(1, 0, 0, 0));
  scene.limits.max_depth = 8;
  scene.limits.min_flux_rel = 1e-9;
  const TraceResult r = trace_scene(chaton, scene);
  EXPECT_LT(r.energy.relative_error(), 1e-12);
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  int checked = 0;
  for (const auto& e : r.exit_beams) {
    if (e.flux_w < 1e-6 * r.energy.input_w) continue;
    const Eigen::Vector3d turned = turn * e.direction_in_rig;
    bool found = false;
    for (const auto& other : r.exit_beams) {
      if ((other.direction_in_rig - turned).norm() < 1e-9 &&
          std::abs(other.flux_w - e.flux_w) < 1e-9 * r.energy.input_w) {
        found = true;
      }
    }
    EXPECT_TRUE(found) << e.events;
    ++checked;
  }
  EXPECT_GT(checked, 16);
}

// Extremes: n near 1 (nearly everything passes straight), grazing incidence, a beam whose
// centre runs through a stone vertex.
TEST(Tracer, ExtremesStayFiniteAndBalanced) {
  std::mt19937 rng(9);
  for (double n : {1.0001, 2.7}) {
    const Stone stone = random_stone(rng, n, 0.0);
    for (const Eigen::Vector3d& d :
         {Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(1, 0, -1e-9), Eigen::Vector3d(1, 1, 1)}) {
      const TraceResult r = trace_scene(stone, one_beam_scene(d, 3.0, Eigen::Vector4d(1, 0, 0, 0)));
      EXPECT_LT(r.energy.relative_error(), 1e-12);
      for (const auto& e : r.exit_beams)
        EXPECT_TRUE(std::isfinite(e.flux_w) && e.direction_in_rig.allFinite());
    }
  }
  // Cube along its diagonal: the beam centre is a vertex shared by three front faces.
  Stone cube;
  cube.material.refractive_index.constant = 1.5;
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {1, -1}) {
      Eigen::Vector3d normal = Eigen::Vector3d::Zero();
      normal[axis] = sign;
      cube.facets.push_back({"f" + std::to_string(cube.facets.size()), "side", normal, 1.0});
    }
  const TraceResult r =
      trace_scene(cube, one_beam_scene(-Eigen::Vector3d::Ones(), 0.5, Eigen::Vector4d(1, 0, 0, 0)));
  EXPECT_LT(r.energy.relative_error(), 1e-12);
  EXPECT_EQ(r.energy.missed_w, 0.0 * r.energy.missed_w);  // all inside the silhouette
  int reflections = 0;
  for (const auto& e : r.exit_beams) reflections += (e.events == "R") ? 1 : 0;
  EXPECT_EQ(reflections, 3);  // one per front face
}

// Normal incidence on a clear slab: the front reflection is ((n-1)/(n+1))^2 (eq. 5.13 at
// theta = 0) and the first transmitted beam (1 - R)^2.
TEST(Tracer, SlabAtNormalIncidenceMatchesFresnel) {
  const double n = 1.5;
  Stone slab = make_cut("flat_square", {{"side_mm", 10.0}, {"thickness_mm", 1.0}}, Material{});
  slab.material.refractive_index.constant = n;
  const TraceResult r = trace_scene(
      slab, one_beam_scene(-Eigen::Vector3d::UnitZ(), 1.0, Eigen::Vector4d(1, 0, 0, 0)));
  const double input = r.energy.input_w;
  const double reflectance = std::pow((n - 1) / (n + 1), 2);
  bool saw_r = false, saw_tt = false;
  for (const auto& e : r.exit_beams) {
    if (e.events == "R") {
      EXPECT_NEAR(e.flux_w / input, reflectance, 1e-14);
      saw_r = true;
    }
    if (e.events == "TT") {
      EXPECT_NEAR(e.flux_w / input, (1 - reflectance) * (1 - reflectance), 1e-14);
      EXPECT_NEAR(e.direction_in_rig.z(), -1.0, 1e-15);
      saw_tt = true;
    }
  }
  EXPECT_TRUE(saw_r && saw_tt);
  EXPECT_NEAR(input, M_PI * 1.0, 1e-12);  // the polygon has the disc's area
}

// Beer's law (eq. 7.3) across a slab of thickness t: the TT beam carries
// (1 - R)^2 exp(-beta t) of the input.
TEST(Tracer, SlabAbsorptionFollowsBeer) {
  const double n = 1.5, beta = 0.7, t = 2.0;
  Stone slab = make_cut("flat_square", {{"side_mm", 10.0}, {"thickness_mm", t}}, Material{});
  slab.material.refractive_index.constant = n;
  slab.material.absorption.constant_per_mm = beta;
  const TraceResult r = trace_scene(
      slab, one_beam_scene(-Eigen::Vector3d::UnitZ(), 1.0, Eigen::Vector4d(1, 0, 0, 0)));
  const double reflectance = std::pow((n - 1) / (n + 1), 2);
  for (const auto& e : r.exit_beams) {
    if (e.events == "TT") {
      EXPECT_NEAR(e.flux_w / r.energy.input_w, std::pow(1 - reflectance, 2) * std::exp(-beta * t),
                  1e-13);
    }
  }
  EXPECT_LT(r.energy.relative_error(), 1e-12);
  EXPECT_GT(r.energy.absorbed_w, 0.0);
}

}  // namespace
}  // namespace facetlab::forward

namespace facetlab::forward {
namespace {

// Dispersion: beams of two wavelengths in one scene are traced exactly as if each were
// alone in a stone of constant index n(lambda) (Sellmeier of N-BK7).
TEST(Tracer, WavelengthsAreTracedWithTheirOwnIndex) {
  const Material bk7 = *named_material("crown_glass");
  const Stone chaton = make_cut("chaton", {}, bk7);
  Scene both = one_beam_scene(Eigen::Vector3d(0.2, 0.1, -1), 1.0, Eigen::Vector4d(1, 0, 0, 0));
  both.beams[0].wavelength_nm = 486.1;
  both.beams.push_back(both.beams[0]);
  both.beams[1].wavelength_nm = 656.3;
  const TraceResult r = trace_scene(chaton, both);
  EXPECT_TRUE(r.dispersion);
  for (int k = 0; k < 2; ++k) {
    Stone constant = chaton;
    constant.material = Material{};
    constant.material.refractive_index.constant = bk7.index_at(both.beams[k].wavelength_nm);
    Scene alone = both;
    alone.beams = {both.beams[k]};
    const TraceResult single = trace_scene(constant, alone);
    size_t matched = 0;
    for (const auto& e : r.exit_beams) {
      if (e.input_beam != k) continue;
      const auto& other = single.exit_beams[matched++];
      EXPECT_EQ(e.path, other.path);
      EXPECT_LT((e.direction_in_rig - other.direction_in_rig).norm(), 1e-15);
      EXPECT_NEAR(e.flux_w, other.flux_w, 1e-15);
    }
    EXPECT_EQ(matched, single.exit_beams.size());
  }
  // Blue bends more: the index differs by ~0.008, so some exit directions differ.
  double largest_difference = 0.0;
  for (size_t i = 0; i < r.exit_beams.size(); ++i) {
    for (size_t j = 0; j < r.exit_beams.size(); ++j) {
      if (r.exit_beams[i].input_beam == 0 && r.exit_beams[j].input_beam == 1 &&
          r.exit_beams[i].path == r.exit_beams[j].path &&
          r.exit_beams[i].events == r.exit_beams[j].events) {
        largest_difference =
            std::max(largest_difference,
                     (r.exit_beams[i].direction_in_rig - r.exit_beams[j].direction_in_rig).norm());
      }
    }
  }
  EXPECT_GT(largest_difference, 1e-3);
}

// The beam-count limit stops the trace early and what it leaves is untraced, not lost.
TEST(Tracer, BeamLimitKeepsTheBalance) {
  Material glass;
  glass.refractive_index.constant = 1.7;
  const Stone brilliant = make_cut("round_brilliant", {}, glass);
  Scene scene = one_beam_scene(-Eigen::Vector3d::UnitZ(), 10.0, Eigen::Vector4d(1, 0, 0, 0));
  scene.limits.max_depth = 40;
  scene.limits.min_flux_rel = 0.0;
  scene.limits.max_beams = 200;
  const TraceResult r = trace_scene(brilliant, scene);
  EXPECT_TRUE(r.stopped_by_beam_limit);
  EXPECT_LE(r.beams_created, 200 + 57);  // the pieces of the last split still finish
  EXPECT_GT(r.energy.untraced_w, 0.0);
  EXPECT_LT(r.energy.relative_error(), 1e-12);
}

// Traces land on the screen: plane hits satisfy the plane equation, sphere hits the sphere
// equation, and the irradiance is flux over the footprint.
TEST(Tracer, ScreenTracesLieOnTheScreen) {
  Material glass;
  glass.refractive_index.constant = 1.55;
  const Stone chaton = make_cut("chaton", {}, glass);
  Scene scene = one_beam_scene(Eigen::Vector3d(0.05, 0, -1), 1.5, Eigen::Vector4d(1, 0, 0, 0));
  scene.screen.kind = Screen::Kind::kPlane;
  scene.screen.point_in_rig = Eigen::Vector3d(0, 0, 50);
  scene.screen.normal_in_rig = -Eigen::Vector3d::UnitZ();
  const TraceResult plane = trace_scene(chaton, scene);
  int on_plane = 0;
  for (const auto& e : plane.exit_beams) {
    if (!e.screen) continue;
    ++on_plane;
    EXPECT_GT(e.direction_in_rig.z(), 0.0);  // only upward beams reach a screen above
    EXPECT_NEAR(e.screen->centroid_in_rig.z(), 50.0, 1e-9);
    for (const auto& p : e.screen->polygon_in_rig) EXPECT_NEAR(p.z(), 50.0, 1e-9);
    EXPECT_NEAR(e.screen->irradiance_w_per_mm2 * e.screen->area_mm2, e.flux_w, 1e-12 * e.flux_w);
    EXPECT_NEAR(e.screen->area_mm2, e.area_mm2 / e.direction_in_rig.z(), 1e-9 * e.screen->area_mm2);
  }
  EXPECT_GT(on_plane, 5);
  scene.screen.kind = Screen::Kind::kSphere;
  scene.screen.center_in_rig = Eigen::Vector3d::Zero();
  scene.screen.radius_mm = 80.0;
  const TraceResult sphere = trace_scene(chaton, scene);
  for (const auto& e : sphere.exit_beams) {
    ASSERT_TRUE(e.screen.has_value());  // every beam leaving the stone meets the sphere
    EXPECT_NEAR(e.screen->centroid_in_rig.norm(), 80.0, 1e-9);
  }
}

}  // namespace
}  // namespace facetlab::forward
