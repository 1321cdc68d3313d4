// Parameters of one simulator run: operation, track, vehicle, contact, excitation, sensor,
// numerics and run limits. Defaults are the paper's nominal model (Table 4) plus the values
// docs/simulator.md lists with their sources. SI units throughout.
#pragma once

#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.hpp"

namespace railcm::sim {

inline constexpr double kGravity = 9.80665;  // m/s^2 (same constant as core/monitor)
inline constexpr double kNotSet = std::numeric_limits<double>::quiet_NaN();

// The X2 cabin-car bogie (the outer bogie of the driving trailer). Table 4 values where the
// paper gives them, the rest typical passenger-bogie values (docs/simulator.md).
struct VehicleParams {
  double wheel_radius = 0.46;            // m (Table 4)
  double wheelset_mass = 1340;           // kg (Table 4), unsprung
  double wheelset_roll_inertia = 650;    // kg m^2, estimate: two wheels at 0.75 m + axle + discs
  double axle_load = 15500;              // kg (Table 4): static wheel-rail force per axle / g
  double axle_spacing = 2.9;             // m (Table 4)
  double bogie_mass = 2600;              // kg, frame with mounted equipment (estimate)
  double bogie_pitch_inertia = 1500;     // kg m^2 (estimate)
  double bogie_roll_inertia = 1800;      // kg m^2 (estimate)
  double primary_stiffness = 1.0e6;      // N/m per axle box (typical passenger bogie)
  double primary_damping = 10e3;         // N s/m per axle box (typical)
  double primary_half_spacing = 1.0;     // m, lateral half distance of the axle-box springs
  double contact_half_spacing = 0.75;    // m, lateral half distance of the wheel-rail contacts
  // The car body enters as a constant force on the bogie frame centre, the rest of the axle
  // load: (2 axle_load - 2 wheelset_mass - bogie_mass) * g.
};

// Ceilings of the run limits (set_param and validate refuse a limit above them; why these
// values: docs/simulator.md, "Run limits"). 1e7 steps is 3x the 3e6 of the slowest run the
// other ranges make sensible (30 m of travel at 1 m/s with a 1e-5 s step) and about 4.4 GB of
// histories with 37 sleepers; an hour is the most one simulation of a request may hold a worker.
inline constexpr double kMaxStepsCeiling = 1e7;
inline constexpr double kMaxSecondsCeiling = 3600;

// Run limits: a run over any of them stops with an error instead of hanging its caller.
struct SimLimits {
  double max_dofs = 60000;
  double max_steps = 5e6;
  double max_seconds = 120;  // wall-clock seconds for one run (or one FRF sweep)
};

struct SimParams {
  // Operation.
  double speed = 160.0 / 3.6;   // m/s, constant
  std::string move = "facing";  // 'facing' (travel towards +x) or 'trailing' (towards -x)
  double distance = 10.0;       // m of bogie travel, centred on the sensor position

  // Track.
  std::string track = "crossing";     // 'crossing' or 'plain'
  std::string design = "UIC60";       // 'UIC60' (direct fastening) or 'EV-60E' (resilient pad)
  double pad_stiffness = kNotSet;     // N/m per rail seat; not set: from design (1200e6 / 60e6)
  double pad_damping = kNotSet;       // N s/m per rail seat; not set: from design (25e3 / 6e3)
  double ballast_stiffness = 30e6;    // N/m per m of sleeper (Table 4)
  double ballast_damping = 125e3;     // N s/m per m of sleeper (Table 4)
  int voided_sleepers = 0;            // 0..4 consecutive voided sleepers at void_center
  double void_depth = 1.0e-3;         // m a voided sleeper moves down before it meets ballast
  double void_center = kNotSet;       // m; not set: the dip position (the crossing transition)
  double rail_bending_factor = 1.0;   // crossing-zone rail bending stiffness factor (0.75-1)
  int n_sleepers = 37;
  double sleeper_spacing = 0.6;       // m
  double sleeper_mass = 2400 * 0.26 * 0.22;  // kg per m of sleeper length (concrete, 0.26 x 0.22 m)
  double crossing_start = -2.5;       // m, crossing-zone rail (nose + wing rails) from ...
  double crossing_end = 4.0;          // m ... to, in the track frame (nose tip at x = 0)
  double crossing_ratio = 18.5;       // 1:N, sets the bearer lengths of the crossing panel
  std::string rail_beam = "timoshenko";  // 'timoshenko' or 'euler-bernoulli' (validation limit)
  std::string sleeper_model = "beam";    // 'beam' (Timoshenko bearers) or 'rigid' (rigid masses)

  // Contact.
  std::string contact = "hertz";      // 'hertz' (non-linear, can lose contact) or 'linear'

  // Parametric excitation (the crossing-rail wheels): a V-shaped wheel trajectory dip.
  double dip_angle = 0.010;           // rad, total change of slope (conventions.md)
  double dip_position = 0.3;          // m, x of the vertex (the transition)
  double dip_length = 0.5;            // m, length of each leg of the V
  double dip_blend = 0.25;            // m, the legs' outer ends blend into level track over this
  double dip_rounding = 0.0;          // m, the vertex is rounded over this length (0: sharp)

  // Sensor (the instrumented sleeper) and its measurement chain.
  double sensor_position = 0.3;       // m, x of the instrumented sleeper (track-frame)
  double sensor_lateral = 0.45;       // m, y of the sensor on that sleeper (crossing rail at 0.75)
  double output_rate = 2000;          // Hz, the sensor's sampling rate
  double antialias_cutoff = kNotSet;  // Hz; not set: 0.4 * output_rate (sensor_model.hpp)
  double sensor_range = 0;            // m/s^2, clipping of the measured signal (0: none)

  // Numerics.
  double time_step = 5e-5;            // s
  double element_length = 0.15;       // m, rail elements (node spacing <= this)
  double sleeper_element_length = 0.25;  // m, bearer elements
  double hht_alpha = -0.05;           // HHT-alpha in [-1/3, 0]; 0 is Newmark's trapezoidal rule

  VehicleParams vehicle;
  SimLimits limits;

  // Derived values.
  double pad_stiffness_value() const;  // N/m
  double pad_damping_value() const;    // N s/m
  double void_center_value() const;
  double antialias_cutoff_value() const;
  double direction() const { return move == "trailing" ? -1.0 : 1.0; }
  double static_wheel_load() const { return vehicle.axle_load * kGravity / 2; }

  // Every field checked; the message names the field and the value.
  Status validate() const;
};

// The JSON-facing setter: one place that maps a key to a field. Numbers for numeric keys
// (integers where the field is a count), text for 'move', 'track', 'design', 'contact',
// 'rail_beam', 'sleeper_model'.
// An unknown key, a wrong type or an impossible value is an error naming the key.
Status set_param(SimParams& params, std::string_view key, double value);
Status set_param(SimParams& params, std::string_view key, std::string_view value);

// All accepted keys, in documentation order.
const std::vector<std::string>& sim_param_keys();

}  // namespace railcm::sim
