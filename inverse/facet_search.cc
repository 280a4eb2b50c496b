#include "inverse/facet_search.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "inverse/correspondence.h"
#include "inverse/match_costs.h"
#include "inverse/pixel_grid.h"
#include "inverse/trace_cost.h"
#include "util/math.h"

namespace facetlab::inverse {
namespace {

// The facet's beams in one photo, with what they need to be moved along their paths.
struct PhotoBeams {
  const PhotoObservation* photo;
  const SeatPose* seat;
  const std::array<double, 2>* laser_tilt_rad;
  Eigen::Matrix3d base_rotation;
  double n_stone;
  std::vector<const PredictedBeam*> beams;
  PixelGrid free_px;                       // the free detections' pixels
  std::vector<const DetectedTrace*> free;  // the same detections, in the grid's order
  double log10_flux_scale = 0.0;
};

// How flux disagreement counts (FacetSearchOptions::flux_weight): a beam whose flux cost
// (pair_flux_cost, inverse/correspondence.h) reaches 1 lands nowhere; below that it adds
// px2_per_unit_cost x its cost to the beam's squared distance.
struct FluxTerm {
  double weight = 0.0;  // per decade^2; 0: positions alone
  // A flux sigma of the bulk, 1 / (2.5 sqrt(weight)) decades, costs 1 / 6.25; it adds a
  // centroid sigma squared.
  double px2_per_unit_cost = 0.0;
};

// No flux term without a flux scale for every photo.
FluxTerm flux_term(const FacetSearchOptions& options, std::size_t photos) {
  if (options.log10_flux_scales.size() != photos) return {};
  return {options.flux_weight, 6.25 * options.centroid_sigma_px * options.centroid_sigma_px};
}

// How many beams land within landing_px of a free detection (each detection explains
// one beam at most: the nearest), and the sum of their squared distances.
struct Score {
  int explained = 0;
  double sum_squares_px2 = 0.0;
  double rms_px() const { return explained > 0 ? std::sqrt(sum_squares_px2 / explained) : 0.0; }
  bool better_than(const Score& o) const {
    return explained > o.explained ||
           (explained == o.explained && sum_squares_px2 < o.sum_squares_px2);
  }
};

Score score_normal(const std::vector<PhotoBeams>& photos,
                   std::vector<forward::Plane<double>>* planes, int facet,
                   const Eigen::Vector3d& normal, double landing_px, const FluxTerm& flux) {
  (*planes)[facet].normal = normal;
  Score score;
  std::vector<int> taken;
  for (const PhotoBeams& p : photos) {
    taken.clear();
    for (const PredictedBeam* beam : p.beams) {
      Eigen::Vector2d pixel;
      if (!beam_pixel(p.photo->rig, p.base_rotation, *beam, p.n_stone, *planes,
                      p.seat->rotation_aa.data(), p.seat->offset_mm.data(),
                      p.laser_tilt_rad->data(), &pixel))
        continue;
      double best_px = landing_px;
      const int best = p.free_px.nearest_below(pixel, landing_px, &best_px);
      if (best < 0 || std::find(taken.begin(), taken.end(), best) != taken.end()) continue;
      const double flux_cost = pair_flux_cost(flux.weight, beam->flux_w, beam->log10_flux_sigma,
                                              *p.free[best], p.log10_flux_scale);
      if (flux_cost >= 1.0) continue;  // never matched
      taken.push_back(best);
      ++score.explained;
      score.sum_squares_px2 += best_px * best_px + flux.px2_per_unit_cost * flux_cost;
    }
  }
  return score;
}

// cell_px: the free detections' grid cell, the coarse landing radius.
std::vector<PhotoBeams> beams_of_facet(const forward::Stone& cad, const FitParameters& parameters,
                                       int facet, const std::vector<PhotoObservation>& photos,
                                       const std::vector<std::vector<PredictedBeam>>& beams,
                                       const std::vector<std::vector<int>>& free_detections,
                                       const FacetSearchOptions& options) {
  std::vector<PhotoBeams> facet_beams;
  for (std::size_t p = 0; p < photos.size(); ++p) {
    std::vector<Eigen::Vector2d> free_px;
    std::vector<const DetectedTrace*> free;
    for (int j : free_detections[p]) {
      free_px.push_back(photos[p].detected[j].pixel);
      free.push_back(&photos[p].detected[j]);
    }
    PhotoBeams pb{&photos[p],
                  &parameters.seats[p],
                  &parameters.laser_tilts_rad[p],
                  seat_base_rotation(photos[p].rig, photos[p].turn_deg),
                  cad.material.refractive_index.at(photos[p].rig.laser.wavelength_nm),
                  {},
                  PixelGrid(std::move(free_px), options.coarse_landing_px),
                  std::move(free),
                  p < options.log10_flux_scales.size() ? options.log10_flux_scales[p] : 0.0};
    for (const PredictedBeam& beam : beams[p])
      if (std::find(beam.path.begin(), beam.path.end(), facet) != beam.path.end())
        pb.beams.push_back(&beam);
    facet_beams.push_back(std::move(pb));
  }
  return facet_beams;
}

// How many distinct beams (of the prediction, or of the matches) meet each facet.
std::vector<int> beams_per_facet(std::size_t facets,
                                 const std::vector<const std::vector<int>*>& paths) {
  std::vector<int> count(facets, 0);
  for (const std::vector<int>* path : paths) {
    std::set<int> met(path->begin(), path->end());
    for (int f : met) ++count[f];
  }
  return count;
}

}  // namespace

std::optional<FacetSearchResult> search_facet_normal(
    const forward::Stone& cad, const FitParameters& parameters, int facet,
    const std::vector<PhotoObservation>& photos,
    const std::vector<std::vector<PredictedBeam>>& beams,
    const std::vector<std::vector<int>>& free_detections, const FacetSearchOptions& options) {
  const FluxTerm flux = flux_term(options, photos.size());
  const std::vector<PhotoBeams> facet_beams =
      beams_of_facet(cad, parameters, facet, photos, beams, free_detections, options);
  std::vector<forward::Plane<double>> planes = planes_in_stone(parameters);
  const Eigen::Vector3d current = planes[facet].normal;
  // A tangent basis at the current normal; a grid point (u, v) in rad is the normal
  // current + u e1 + v e2, normalised.
  const Eigen::Vector3d e1 = current.unitOrthogonal(), e2 = current.cross(e1);
  auto normal_at = [&](double u_rad, double v_rad) {
    return (current + u_rad * e1 + v_rad * e2).normalized();
  };

  const double step_rad = options.coarse_step_deg * kRadPerDeg;
  const double max_rad = options.max_deg * kRadPerDeg;
  struct Candidate {
    Score score;
    double u, v;
  };
  auto by_score = [](const Candidate& a, const Candidate& b) {
    return a.score.better_than(b.score);
  };
  std::vector<Candidate> coarse;
  const int n = static_cast<int>(std::round(max_rad / step_rad));
  for (int i = -n; i <= n; ++i) {
    for (int j = -n; j <= n; ++j) {
      const double u = i * step_rad, v = j * step_rad;
      if (u * u + v * v > max_rad * max_rad) continue;
      const Score s = score_normal(facet_beams, &planes, facet, normal_at(u, v),
                                   options.coarse_landing_px, flux);
      if (s.explained > 0) coarse.push_back({s, u, v});
    }
  }
  const std::size_t kept =
      std::min<std::size_t>(coarse.size(), static_cast<std::size_t>(options.coarse_candidates));
  std::partial_sort(coarse.begin(), coarse.begin() + kept, coarse.end(), by_score);

  const Score before =
      score_normal(facet_beams, &planes, facet, current, options.fine_landing_px, flux);
  Candidate best{before, 0.0, 0.0};
  const double fine_rad = options.fine_step_deg * kRadPerDeg;
  const int m = static_cast<int>(std::round(step_rad / fine_rad));
  for (std::size_t c = 0; c < kept; ++c) {
    for (int i = -m; i <= m; ++i) {
      for (int j = -m; j <= m; ++j) {
        const double u = coarse[c].u + i * fine_rad, v = coarse[c].v + j * fine_rad;
        if (u * u + v * v > max_rad * max_rad) continue;
        const Score s = score_normal(facet_beams, &planes, facet, normal_at(u, v),
                                     options.fine_landing_px, flux);
        if (s.better_than(best.score)) best = {s, u, v};
      }
    }
  }

  const bool more =
      best.score.explained >= options.min_explained && best.score.explained > before.explained;
  const bool closer = best.score.explained >= 2 && best.score.explained == before.explained &&
                      before.sum_squares_px2 - best.score.sum_squares_px2 > options.closer_by_px2;
  if (!more && !closer) return std::nullopt;
  const Eigen::Vector3d normal = normal_at(best.u, best.v);
  return FacetSearchResult{{normal.x(), normal.y(), normal.z()},
                           best.score.explained,
                           before.explained,
                           best.score.rms_px(),
                           before.rms_px()};
}

std::vector<int> traces_per_facet(const std::vector<MatchedTrace>& matched, std::size_t facets) {
  std::vector<const std::vector<int>*> paths;
  for (const MatchedTrace& m : matched) paths.push_back(&m.beam.path);
  return beams_per_facet(facets, paths);
}

bool meets_any(const std::vector<int>& path, const std::set<int>& facets) {
  return std::any_of(path.begin(), path.end(), [&](int f) { return facets.count(f) > 0; });
}

std::vector<std::vector<int>> free_detections_for(const std::set<int>& searched,
                                                  const std::vector<MatchedTrace>& matched,
                                                  const std::vector<PhotoObservation>& photos) {
  std::vector<std::vector<bool>> taken(photos.size());
  for (std::size_t p = 0; p < photos.size(); ++p) taken[p].assign(photos[p].detected.size(), false);
  for (const MatchedTrace& m : matched)
    if (!meets_any(m.beam.path, searched)) taken[m.photo][m.detected] = true;
  std::vector<std::vector<int>> free(photos.size());
  for (std::size_t p = 0; p < photos.size(); ++p)
    for (std::size_t j = 0; j < taken[p].size(); ++j)
      if (!taken[p][j]) free[p].push_back(static_cast<int>(j));
  return free;
}

std::vector<SearchedFacet> facets_to_search(std::size_t facets,
                                            const std::vector<MatchedTrace>& matched,
                                            const std::vector<std::vector<PredictedBeam>>& beams) {
  // Fewer than four: a facet with two or three matched traces may have them wrong (the
  // search moves it only if more of its beams then land, at least three within 1 px, or
  // as many much closer: FacetSearchOptions).
  constexpr int kSeenTraces = 4;
  // A locked facet: its matched share below half the median facet's. Facets with fewer
  // predicted beams than kShareMinBeams have too few for a share to mean anything.
  constexpr double kLockedShareOfMedian = 0.5;
  constexpr int kShareMinBeams = 20;
  // A locked facet moves only if this share of its predicted beams lands: ten times the
  // ~1 % chance that one beam lands within 1 px of a free detection (FacetSearchOptions).
  constexpr double kLockedMinLandingShare = 0.1;
  std::vector<const std::vector<int>*> predicted_paths;
  for (const auto& photo : beams)
    for (const PredictedBeam& b : photo) predicted_paths.push_back(&b.path);
  const std::vector<int> matched_per_facet = traces_per_facet(matched, facets);
  const std::vector<int> predicted_per_facet = beams_per_facet(facets, predicted_paths);
  std::vector<double> share(facets, 0.0), shares;
  for (std::size_t f = 0; f < facets; ++f) {
    share[f] = predicted_per_facet[f] > 0
                   ? static_cast<double>(matched_per_facet[f]) / predicted_per_facet[f]
                   : 0.0;
    if (predicted_per_facet[f] >= kShareMinBeams) shares.push_back(share[f]);
  }
  const double median_share = shares.empty() ? 0.0 : upper_median_in_place(shares);
  std::vector<SearchedFacet> searched;
  for (std::size_t f = 0; f < facets; ++f) {
    const bool unseen = matched_per_facet[f] < kSeenTraces;
    const bool locked =
        predicted_per_facet[f] >= kShareMinBeams && share[f] < kLockedShareOfMedian * median_share;
    const int min_explained =
        locked && !unseen
            ? static_cast<int>(std::ceil(kLockedMinLandingShare * predicted_per_facet[f]))
            : 0;
    if (unseen || locked) searched.push_back({static_cast<int>(f), unseen, min_explained});
  }
  std::stable_sort(searched.begin(), searched.end(),
                   [&](const SearchedFacet& a, const SearchedFacet& b) {
                     return share[a.facet] < share[b.facet];
                   });
  return searched;
}

}  // namespace facetlab::inverse
