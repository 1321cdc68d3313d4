// The vehicle-crossing simulator: the X2 cabin-car bogie rolling at constant speed over the
// FE track, excited by the wheel trajectories, from static equilibrium. Implicit HHT-alpha
// time integration on sparse matrices; the effective matrix is factorised once per run by
// CHOLMOD and the contact and void non-linearities are solved exactly on the interface DOFs
// at every step (interface_solver.hpp). See docs/simulator.md.
#pragma once

#include <vector>

#include "core/eigen_types.hpp"
#include "core/sim/sim_params.hpp"
#include "core/sim/wheel_trajectory.hpp"
#include "core/status.hpp"
#include "core/stop_token.hpp"

namespace railcm::sim {

// Wheel index: 2 * wheelset + side (wheelset 0 leads; side 0 is the crossing rail).
inline constexpr int kLeadingCrossingWheel = 0;
inline constexpr int kTrailingCrossingWheel = 2;

struct SimResult {
  // Full-rate histories at every time step, sample 0 the static equilibrium at t = 0.
  double time_step = 0;
  Vec t;                       // s
  Vec x_lead;                  // m, x of the leading wheelset
  Mat contact_force;           // N, one column per wheel (Q >= 0)
  Mat wheel_displacement;      // m, vertical displacement of each wheel's contact point
  Mat rail_displacement;       // m, each rail under its wheel
  Mat sleeper_displacement;    // m, every sleeper at its crossing-rail seat (column = sleeper)
  Vec sensor_u, sensor_v, sensor_a;  // instrumented sleeper at the sensor point: m, m/s, m/s^2

  // As the sensor delivers it: output_rate samples after the anti-alias model.
  double output_rate = 0;
  Vec out_t, out_x_lead, out_q1, out_q2, out_u, out_v;  // q1/q2: crossing-rail wheel, lead/trail
  std::vector<float> out_a;    // m/s^2, float32 like a recording

  // Run facts.
  int steps = 0;
  int dofs = 0;
  int interface_dofs = 0;
  int factorisations = 0;
  double seconds = 0;
  double static_wheel_load[4] = {0, 0, 0, 0};  // N, at t = 0
  int newton_iterations = 0;     // total over the run
  int unconverged_steps = 0;     // steps whose interface solve hit an iteration limit
  int sensor_sleeper = 0;        // index of the instrumented sleeper
  std::vector<double> sleeper_x; // m
};

// Runs the simulation for the given excitation (validated: each excited wheel starts at
// least 2 m before its excitation and ends at least 2 m after it). `stop` (optional, set from
// another thread) is polled at every time step and beside each wall-clock check of the set-up:
// once set, the run returns the error "interrupted" (kInterruptedMessage) within one step.
Status simulate(const SimParams& params, const SimExcitation& excitation, SimResult& result,
                const StopToken* stop = nullptr);

// Same, with the parametric dip of the params (make_dip_excitation).
Status simulate(const SimParams& params, SimResult& result, const StopToken* stop = nullptr);

}  // namespace railcm::sim
