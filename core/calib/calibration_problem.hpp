// The calibration objective of the paper's section 6: the RMS difference between measured and
// simulated sleeper displacement over 10 m of bogie travel, over the measured passages chosen
// (those nearest the dominant speed). One simulation per parameter set (S1002 at the dominant
// speed, as the paper); its float32 acceleration goes through the same reconstruction as the
// measured ones (displacement_signature), so both carry the same processing.
#pragma once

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

struct CalibrationProblem {
  sim::SimParams base;            // the crossing's parameters; the track parameters are set per evaluation
  sim::SimExcitation excitation;  // the S1002 wheel over the crossing
  SearchSpace space;
  SignatureOptions signature;
  double pad_seconds = kRestPadSeconds;
  std::vector<Vec> measured;      // displacement signature of each measured passage
  Vec measured_mean;
  double measured_spread = 0;     // mean square of the passages about their mean (m^2)
};

// Reconstructs the passages' signatures. Errors name the passage (by index) that failed.
Status make_calibration_problem(const sim::SimParams& base, const sim::SimExcitation& excitation,
                                const SearchSpace& space, const std::vector<MeasuredPassage>& passages,
                                CalibrationProblem& problem);

// One simulation: objective = sqrt(mean over passages and samples of (u_meas - u_sim)^2) in m;
// residual = (mean u_meas - u_sim) / sqrt(samples), so objective^2 = |residual|^2 + spread.
Status evaluate_track_parameters(const CalibrationProblem& problem, const TrackParameters& t, Evaluation& out);

// A batch on `threads` threads (each evaluation on its own); a failed simulation leaves NaN and
// its message in the evaluation.
void evaluate_batch(const CalibrationProblem& problem, const std::vector<TrackParameters>& points, unsigned threads,
                    std::vector<Evaluation>& out);

}  // namespace railcm::calib
