// The calibration objective of the paper's section 6: the RMS difference between measured and
// simulated sleeper displacement over 10 m of bogie travel, over the measured passages chosen
// (those nearest the dominant speed). The measured passages are a mix of wheels at speeds
// around the dominant one, so each evaluation simulates what they are: a set of cases (a few
// speed quantiles of the measured passages × a few wheel profiles over the crossing), whose
// mean signature is compared with the measured passages' mean. Every simulated float32
// acceleration goes through the same reconstruction as the measured ones
// (displacement_signature), so both carry the same processing.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/calib/displacement_signature.hpp"
#include "core/calib/track_search.hpp"
#include "core/eigen_types.hpp"
#include "core/sim/simulator.hpp"
#include "core/status.hpp"

namespace railcm::calib {

struct MeasuredPassage {
  Vec accel;            // m/s^2, as recorded
  double fs = 2000;     // Hz
  double speed = 0;     // m/s
  double t_center = 0;  // s, the bogie centre passes the sensor (middle of its 10 m window)
};

// Calibration resolution: twice the simulator's default time step and rail element length (the
// documented coarse setting, within 0.2 % of the defaults on displacement), 14 m of travel
// (the bogie starts and ends 7 m from the sensor, where the sleeper is at rest).
inline constexpr double kCalibrationTimeStep = 1e-4;
inline constexpr double kCalibrationElementLength = 0.3;
inline constexpr double kCalibrationDistance = 14.0;

// One simulation of every evaluation: a wheel over the crossing at a speed.
struct SimulationCase {
  std::string label;              // e.g. the wheel id
  double speed = 0;               // m/s
  double dip_position = 0;        // m, the wheel's transition (where the voids centre)
  sim::SimExcitation excitation;  // the wheel's trajectory over the crossing
};

// `count` speeds at the quantiles (k + 1/2) / count of the passages' speeds (linear between
// order statistics); one speed, the median, for count = 1. Errors: no speed, count < 1.
Status speed_quantiles(const std::vector<double>& speeds, int count, std::vector<double>& out);

struct CalibrationProblem {
  sim::SimParams base;                 // the crossing's parameters; track parameters and speed set per case
  std::vector<SimulationCase> cases;   // simulated per evaluation, their signatures averaged
  SearchSpace space;
  SignatureOptions signature;
  double pad_seconds = kRestPadSeconds;
  std::vector<Vec> measured;      // displacement signature of each measured passage
  Vec measured_mean;
  double measured_spread = 0;     // mean square of the passages about their mean (m^2)
};

// Reconstructs the passages' signatures (with problem.signature and problem.pad_seconds as
// the caller set them; everything else is replaced). Errors name the passage (by index) that failed, or an
// empty case list.
Status make_calibration_problem(const sim::SimParams& base, const std::vector<SimulationCase>& cases,
                                const SearchSpace& space, const std::vector<MeasuredPassage>& passages,
                                CalibrationProblem& problem);

// The signature of one case at the parameters t.
// `stop` (optional) ends the simulation early with "interrupted".
Status simulated_signature(const CalibrationProblem& problem, const TrackParameters& t, size_t case_index, Vec& u,
                           const StopToken* stop = nullptr);

// From the cases' signatures: objective = sqrt(mean over passages and samples of
// (u_meas - mean over cases of u_sim)^2) in m; residual = (mean u_meas - mean u_sim) / sqrt(samples),
// so objective^2 = |residual|^2 + spread.
Status combine_signatures(const CalibrationProblem& problem, const std::vector<Vec>& simulated, Evaluation& out);

// Every case, one after the other.
Status evaluate_track_parameters(const CalibrationProblem& problem, const TrackParameters& t, Evaluation& out);

// A batch on `threads` threads (each simulation of each point on its own, so that a batch of
// one point still uses every thread); a failed simulation leaves NaN and its message in the
// evaluation. Runs on core/calib/parallel_for_each's pool while the calling thread polls
// `stop` (optional; every 50 ms at most): once it returns true, the running simulations end
// within a time step, `out` is cleared and the function returns false (nothing evaluated is
// kept: a rerun evaluates the batch again). Returns true when every point was evaluated.
bool evaluate_batch(const CalibrationProblem& problem, const std::vector<TrackParameters>& points, unsigned threads,
                    std::vector<Evaluation>& out, const std::function<bool()>& stop = {});

}  // namespace railcm::calib
