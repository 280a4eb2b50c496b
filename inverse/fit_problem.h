#pragma once

// The Ceres problem of one fit pass (inverse/reconstruct.cc runs the rounds around it):
// the CAD prior on every block, a position residual per matched trace along its fixed
// facet path (inverse/trace_cost.h), optionally a flux residual, a robust loss, and the
// solve. Also which facets the covariance says the photos do not determine.

#include <ceres/problem.h>

#include <set>
#include <string>
#include <vector>

#include "forward/stone.h"
#include "inverse/fit_covariance.h"
#include "inverse/fit_parameters.h"
#include "inverse/prediction.h"
#include "inverse/reconstruct.h"
#include "inverse/trace_cost.h"

namespace facetlab::inverse {

// A predicted beam matched to a detection in one photo.
struct MatchedTrace {
  int photo = 0;
  PredictedBeam beam;
  int detected = -1;
};

// Every block of the fit, owned by FitParameters.
struct Blocks {
  std::vector<double*> normals, distances, seat_rotations, seat_offsets, laser_tilts;
};

Blocks blocks_of(FitParameters* parameters);

// The blocks of one trace's position residual, in TracePositionCost's order.
std::vector<double*> position_blocks(const TracePositionCost& cost, const Blocks& blocks,
                                     int photo);

// The blocks of a tied model's residual (inverse/trace_cost.h, tied_model_cost_function):
// the model's value blocks, then the photo's nuisance blocks.
std::vector<double*> tied_model_blocks(const std::vector<double*>& value_blocks,
                                       const Blocks& blocks, int photo);

struct CutModel;

struct ProblemSetup {
  const std::vector<PhotoObservation>* photos = nullptr;
  const forward::Stone* cad = nullptr;
  const FitParameters* prior = nullptr;  // the centre of every block's prior
  const ReconstructOptions* options = nullptr;
  const CutModel* cut = nullptr;  // the cut model's (inverse/cut_model.h); null: free facets
  HeldFacets held;                // held constant at their prior value
  double cauchy_scale_px = 0.0;   // > 0: Cauchy loss of this scale instead of Huber
  // The tier model of the optional coarse first passes (ReconstructOptions::coarse_passes).
  const CutModel* coarse = nullptr;
  // Distances are fitted only once the rounds are over: trace positions barely determine
  // them (sigma 15-50 um on a brilliant), so inside the rounds they drift by tens of um,
  // which on a brilliant opens and closes sliver beams and changes predicted fluxes and
  // derails the next match (measured: docs/reconstruction.md).
  bool distances_free = false;
  std::vector<double> log10_flux_scales;  // per photo, for the flux residuals
};

// The photos' nuisance priors: no rotation or offset on the seat, with the tolerances as
// sigmas; no laser tilt, with its tolerance, or the tilt held at zero without one.
void add_photo_priors(const ProblemSetup& setup, const Blocks& blocks, ceres::Problem* problem);

// The position residual of a matched trace, with its detection's sigma (floored).
TracePositionCost position_cost(const ProblemSetup& setup, const MatchedTrace& m);

// Cauchy while the gate is wide (setup.cauchy_scale_px > 0), Huber once it is final.
ceres::LossFunction* trace_loss(const ProblemSetup& setup, double sigma_px);

struct SolveOutcome {
  int iterations = 0;
  bool usable = false;
  std::string report;
};

// Every fit, with the options' tolerances on one thread (a batch runs one fit per core).
SolveOutcome run_solver(const ReconstructOptions& options, ceres::Problem* problem);

// The free-facet problem of the matched traces at the blocks' current values, as solve()
// fits it: the priors, a position residual per trace, the held blocks constant.
// trace_blocks, if given, gets matched[i]'s position block (null: left out, its path not
// allowed at these values).
void build_problem(const ProblemSetup& setup, const std::vector<MatchedTrace>& matched,
                   const Blocks& blocks, ceres::Problem* problem,
                   std::vector<ceres::ResidualBlockId>* trace_blocks);

// The free-facet fit of the matched traces from the parameters' current values; with a
// covariance, also the covariance at the solution.
SolveOutcome solve(const ProblemSetup& setup, const std::vector<MatchedTrace>& matched,
                   FitParameters* parameters, FitCovariance* covariance);

// The facets no trace constrains beyond their prior (posterior sigma above
// determined_ratio x prior sigma): held there in the final pass. An invalid covariance
// determines nothing: every facet is held.
HeldFacets undetermined_facets(const FitCovariance& covariance, std::size_t facets,
                               const ReconstructOptions& options);

void reset_held_to_prior(const HeldFacets& held, const FitParameters& prior,
                         FitParameters* parameters);

}  // namespace facetlab::inverse
