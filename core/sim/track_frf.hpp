// Frequency response of the linear track model (no vehicle; voided sleepers unsupported):
// (K + i w C - w^2 M) x = F solved per frequency with a sparse complex LU whose pattern is
// analysed once. Gives the paper's Figure 11 accelerance at the sensor and the rail's
// direct receptance at mid-span.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/eigen_types.hpp"
#include "core/sim/static_track.hpp"
#include "core/stop_token.hpp"

namespace railcm::sim {

enum class FrfResponse {
  kSleeperAccelerance,  // (m/s^2)/N at the sensor, unit load on the crossing rail above its sleeper
  kRailReceptance,      // m/N, crossing rail at mid-span after the sensor sleeper, load at the same point
};

// Complex FRF at the given frequencies (Hz, > 0). `stop` (optional, set from another thread) is
// polled before each frequency's factorisation: once set, the sweep returns "interrupted".
Status track_frf(const SimParams& params, FrfResponse response, ConstVecRef frequencies, Eigen::VectorXcd& frf,
                 const StopToken* stop = nullptr);

// General form: unit-amplitude loads (PointLoad.force is the complex weight's real factor,
// downwards positive) and the response (displacement per N, z up) of rail `rail` at x.
Status rail_receptance(const SimParams& params, const std::vector<PointLoad>& loads, int rail, double x,
                       ConstVecRef frequencies, Eigen::VectorXcd& frf, const StopToken* stop = nullptr);

}  // namespace railcm::sim
