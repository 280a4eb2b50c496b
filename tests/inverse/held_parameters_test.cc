#include "inverse/held_parameters.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

namespace facetlab::inverse {
namespace {

// A final match of one photo: facet 0 met by two traces, facet 1 by one whose flux agrees
// with its beam's, facet 2 by one whose flux is 10x off (16 x 1^2 at weight 16: a cost of
// 16, not below 1), facets 3 and 4 by none, facet 4 held already. A trace's two coordinates
// fit any normal; only a second trace or an agreeing flux confirms one.
TEST(UnconfirmedNormals, AreThoseNoSecondTraceOrAgreeingFluxConfirms) {
  PhotoObservation photo;
  std::vector<MatchedTrace> matches;
  auto add = [&](std::vector<int> path, double predicted_w, double detected_flux) {
    DetectedTrace d;
    d.flux = detected_flux;
    photo.detected.push_back(d);
    MatchedTrace m;
    m.beam.path = path;
    m.beam.events = std::string(path.size(), 'R');
    m.beam.flux_w = predicted_w;
    m.detected = static_cast<int>(photo.detected.size()) - 1;
    matches.push_back(m);
  };
  add({0}, 1.0, 1.0);
  add({0}, 1.0, 10.0);
  add({1}, 1.0, 1.1);
  add({2}, 1.0, 10.0);
  FitState state;
  state.flux_scales = {0.0};
  state.flux_weight = 16.0;
  HeldFacets held;
  held.normals = {4};
  EXPECT_EQ(unconfirmed_normals(matches, {photo}, state, held, 5), (std::set<int>{2, 3}));
  // Without a flux weight nothing checks a flux: facet 1's lone trace no longer confirms it.
  state.flux_weight = 0.0;
  EXPECT_EQ(unconfirmed_normals(matches, {photo}, state, held, 5), (std::set<int>{1, 2, 3}));
}

}  // namespace
}  // namespace facetlab::inverse
