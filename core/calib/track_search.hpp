// The two searches of the calibration (the paper's section 6): the two-step brute-force grid
// search (a coarse grid over the whole space, then a fine grid around its best point, with fine
// steps of half the recovery tolerances), and an automated optimiser for the mixed-integer
// problem: Levenberg-Marquardt on the displacement residuals in the continuous parameters
// (forward-difference Jacobians), started for every void count 0..4 from the start point; after
// a screening of a few steps (optionally with a cheaper objective) the count(s) with the lowest
// objective are refined (Broyden-updated Jacobians). Both record every evaluation.
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "core/calib/track_parameters.hpp"
#include "core/eigen_types.hpp"
#include "core/status.hpp"

namespace railcm::calib {

struct Evaluation {
  double objective = std::numeric_limits<double>::quiet_NaN();  // m (RMS displacement difference)
  Vec residual;        // the differences whose RMS is the objective, for Levenberg-Marquardt
  std::string error;   // a simulation that failed: its objective is NaN
  int simulations = 1; // simulator runs this evaluation cost
};

// Evaluates a batch of parameter sets (the caller may spread it over threads) in order;
// returns false to stop the search (an interrupt).
using BatchObjective = std::function<bool(const std::vector<TrackParameters>&, std::vector<Evaluation>&)>;

struct TraceEntry {
  std::string phase;  // 'coarse', 'fine', 'screening', 'optimiser'
  TrackParameters parameters;
  double objective = std::numeric_limits<double>::quiet_NaN();  // of the phase's objective
  std::string note;
  int simulations = 1;
};

struct SearchResult {
  TrackParameters best;  // the lowest objective (screening evaluations of a separate objective excluded)
  double objective = std::numeric_limits<double>::infinity();
  int evaluations = 0;
  int simulations = 0;   // the evaluations' simulator runs
  bool stopped = false;  // the objective asked to stop
  std::vector<TraceEntry> trace;
};

struct GridOptions {
  // Coarse grid: every void count, these depths (for counts > 0), ballast and pad stiffness;
  // damping and bending factor at the start point.
  std::vector<double> coarse_void_depth{0.5e-3, 1.0e-3, 1.5e-3, 2.0e-3, 2.5e-3};
  std::vector<double> coarse_ballast_stiffness{10e6, 14.142e6, 20e6, 28.284e6, 40e6};
  std::vector<double> coarse_pad_stiffness{30e6, 60e6, 120e6};
  // Fine grid around the coarse best (its void count): +-fine_half_steps steps of half the
  // tolerances (void depth 0.1 mm, ballast stiffness 7 %, pad stiffness 12 %), enough to span
  // the coarse cell, and these damping factors and bending factors.
  int fine_half_steps = 3;
  double fine_void_depth_step = 0.1e-3;
  double fine_ballast_ratio = 1.07;
  double fine_pad_ratio = 1.12;
  std::vector<double> fine_damping_factors{0.7, 1.0, 1.0 / 0.7};
  std::vector<double> fine_bending{0.8, 0.875, 0.95};
  int batch = 8;  // evaluations per call of the objective
};

struct OptimiserOptions {
  // Screening: for every void count 0..4 this many Levenberg-Marquardt steps from the start
  // point, with a forward-difference Jacobian at every accepted point (or, screening_broyden,
  // only at the start, Broyden-updated afterwards: cheaper, but on the rugged objective of a
  // voided crossing it picked the wrong count at SG 21B).
  int screening_iterations = 2;
  bool screening_broyden = false;
  int keep = 1;                  // void counts refined after the screening (lowest objectives)
  // More counts refined when their screening objective is within keep_ratio of the best (up to
  // keep_max in all). Two, because the screening's two LM steps from the start point rank close
  // counts wrongly (the hidden truth's count came second at HO 22A, ratio 1.016, and VAD 131,
  // 1.196; docs/calibration.md), and a second refined count costs VAD 102 35 simulations.
  int keep_max = 2;
  double keep_ratio = 1.25;
  // Refinement of each kept count with the objective: its Jacobian once by forward differences,
  // then at most max_iterations trial steps, the Jacobian carried along by Broyden's rank-one
  // update (one evaluation a step); recomputed after two rejected trials in a row. A cap, not
  // the usual stop: the tolerance below ends most branches first. Six stopped branches still
  // descending far from the truth (SG 21B's two-void branch at 0.070 mm, the truth's count,
  // whose objective at the truth is 0.048 mm).
  int max_iterations = 20;
  double difference_step = 0.04; // forward-difference step in unit coordinates
  double tolerance = 0.01;       // stop when no unit coordinate moves more than this
  double lambda = 1e-2;          // initial damping, relative to diag(J^T J)
};

Status grid_search(const SearchSpace& space, const TrackParameters& start, const GridOptions& options,
                   const BatchObjective& objective, SearchResult& result);

Status optimise(const SearchSpace& space, const TrackParameters& start, const OptimiserOptions& options,
                const BatchObjective& objective, SearchResult& result);

// The same with a cheaper screening objective (fewer simulated cases) for the screening of the
// void counts; the refinement and the result use `objective` only. Screening evaluations are in
// the trace (phase 'screening') and in the simulation count.
Status optimise(const SearchSpace& space, const TrackParameters& start, const OptimiserOptions& options,
                const BatchObjective& screening, const BatchObjective& objective, SearchResult& result);

}  // namespace railcm::calib
