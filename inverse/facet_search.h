#pragma once

// A facet that fewer than four matched traces constrain (on a brilliant: an upper girdle
// facet, seen only by a few beams reflected inside five times, whose traces move by tens of
// pixels when it is off by half a degree and so are never matched from the CAD), or one
// locked onto wrong traces (far fewer of its beams matched than the typical facet's), is
// searched for directly: with the other facets fitted, its beams depend on it alone, so
// every normal on a grid around its current one is scored by how many of its beams land
// on a detection that nothing else explains. The consensus of several traces decides, as
// in RANSAC; a least-squares fit could not start, having nothing (or only wrong traces)
// matched.

#include <Eigen/Core>
#include <array>
#include <optional>
#include <set>
#include <vector>

#include "forward/stone.h"
#include "inverse/fit_parameters.h"
#include "inverse/fit_problem.h"
#include "inverse/prediction.h"
#include "inverse/reconstruct.h"

namespace facetlab::inverse {

// A coarse grid, scored with a wide landing radius (a deep beam moves by pixels per 0.05
// deg), then a fine grid around each of the best coarse points, scored with a tight one.
// The tight radius and min_explained make a chance alignment unlikely: free detections
// crowd at ~1 per 300 px^2 in a brilliant's centre, so one beam lands within 1 px of one
// by chance with p ~ 1 %, and three of a facet's ~8 beams at once with p ~ 5e-5 per grid
// point; within 3 px two beams of eight land by chance somewhere on the grid for sure.
struct FacetSearchOptions {
  double max_deg = 1.5;  // how far from the current normal (the CAD prior's 1.5 sigma)
  double coarse_step_deg = 0.05;
  double coarse_landing_px = 3.0;
  int coarse_candidates = 5;
  double fine_step_deg = 0.01;  // around each coarse candidate, +- one coarse step
  double fine_landing_px = 1.0;
  int min_explained = 3;  // at the fine radius; fewer: no evidence, keep the current normal
  // Or as many beams as at the current normal, two at least, landing closer: the sum of
  // their squared distances smaller by this, in px^2 (9 sigma^2 at the fit's 0.3 px floor
  // of a centroid's sigma, ReconstructOptions::min_sigma_px). Two detections of a facet
  // held by its beams of a wrong path ~0.8 px off (a brilliant's upper girdle facet seen
  // in two of three photos, docs/reconstruction.md) then go to the normal whose beams land
  // on them to ~0.1 px. By chance, two given beams land within 0.38 px of free detections
  // (a sum of squares below 0.29 px^2, what 1.1 px^2 must reach) with p ~ 2e-6; over a
  // facet's ~100 pairs of beams and the fine grids' correlated normals, the brilliant
  // fits of docs/reconstruction.md are the check.
  double closer_by_px2 = 0.81;
  // Flux agreement, as the matcher weighs it (inverse/correspondence.h): flux_weight per
  // decade^2 of log10(detected / predicted flux) - the photo's log10_flux_scales entry, 0
  // (or no scales) for positions alone, each beam judged with its own log10_flux_sigma
  // (pair_flux_cost). A beam whose flux cost reaches 1 would never be matched, so it
  // lands nowhere; below that its flux cost adds to its squared distance, a centroid's
  // sigma squared per flux sigma of the bulk squared (1 / (2.5 sqrt(weight)) decades,
  // supported_flux_weight). Positions alone cannot tell a facet's true path from
  // a sibling path split off at an edge, landing as close: the sibling, a sliver, carries
  // a third of the detected flux (a brilliant's upper girdle facet, docs/reconstruction.md),
  // and a chance landing on a bright detection is off by decades.
  double flux_weight = 0.0;
  std::vector<double> log10_flux_scales;  // per photo
  double centroid_sigma_px = 0.3;         // ReconstructOptions::min_sigma_px
};

struct FacetSearchResult {
  std::array<double, 3> normal_in_stone{};
  int explained = 0;         // beams landing on free detections at that normal
  int explained_before = 0;  // at the current normal
  double rms_px = 0.0;       // of the explained beams' distances to their detections
  double rms_before_px = 0.0;
};

// beams: per photo, the prediction at `parameters`; free_detections: per photo, the
// indices of the detections no beam avoiding `facet` is matched to. nullopt when no normal
// explains at least min_explained detections and more than the current one, nor as many
// (two or more) closer by closer_by_px2.
std::optional<FacetSearchResult> search_facet_normal(
    const forward::Stone& cad, const FitParameters& parameters, int facet,
    const std::vector<PhotoObservation>& photos,
    const std::vector<std::vector<PredictedBeam>>& beams,
    const std::vector<std::vector<int>>& free_detections, const FacetSearchOptions& options);

struct SearchedFacet {
  int facet = -1;
  bool unseen = false;  // fewer than four matched traces (else: locked onto wrong ones)
  // The landings a new normal must reach (FacetSearchOptions::min_explained, at least):
  // for a locked facet that is not unseen, a tenth of its predicted beams, ten times what
  // chance lands (an unseen facet's few deep beams land rarely even where it is right).
  // A facet with dozens of beams lands some of them within 1 px of a free detection by
  // chance at almost any normal (~1 % each); moving one on three such landings turned a
  // brilliant's crown facet 2.8 deg off (docs/reconstruction.md).
  int min_explained = 0;
};

// The facets to search, in the order to search them (fewest matched per predicted first):
// those with fewer than kSeenTraces matched traces, and those whose beams are matched
// far less often than the stone's typical facet, a facet locked onto wrong traces. On a
// brilliant fitted 0.4 deg from its CAD the right facets have 24-58 % of their predicted
// beams matched (median 39 %; with 30 % of detections missing and deep beams faint) and
// the two locked lower girdle facets 7 and 10 %.
// beams: per photo, the prediction at the current parameters; matched: the fit's matches.
std::vector<SearchedFacet> facets_to_search(std::size_t facets,
                                            const std::vector<MatchedTrace>& matched,
                                            const std::vector<std::vector<PredictedBeam>>& beams);

// How many matched traces meet each of the stone's `facets` facets (a beam through a facet
// twice counts once).
std::vector<int> traces_per_facet(const std::vector<MatchedTrace>& matched, std::size_t facets);

// Whether the path meets any facet of the set.
bool meets_any(const std::vector<int>& path, const std::set<int>& facets);

// Per photo, the detections no matched beam avoiding every facet of `searched` has taken:
// those the searched facets' own beams may claim. A detection a wrong facet's beam holds
// is free for the others searched with it: two wrong facets hold each other's traces (a
// brilliant's lower girdle facets, docs/reconstruction.md), and a search of one that
// counted the other's holdings as taken could never find its own.
std::vector<std::vector<int>> free_detections_for(const std::set<int>& searched,
                                                  const std::vector<MatchedTrace>& matched,
                                                  const std::vector<PhotoObservation>& photos);

}  // namespace facetlab::inverse
