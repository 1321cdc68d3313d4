// The calibrated track parameters (the paper's section 6, Table 6) and the search space every
// crossing is calibrated in: the same bounds, start point and grids for all, the pad parameters
// only for a resilient-pad design (EV-60E; a UIC60 direct fastening is far stiffer than the
// ballast, so the sleeper displacement cannot identify it).
#pragma once

#include <string>
#include <vector>

#include "core/sim/sim_params.hpp"
#include "core/status.hpp"

namespace railcm::calib {

struct TrackParameters {
  double ballast_stiffness = 0;    // N/m per m of sleeper
  double ballast_damping = 0;      // N s/m per m of sleeper
  double pad_stiffness = 0;        // N/m per rail seat (searched for EV-60E only)
  double pad_damping = 0;          // N s/m per rail seat (EV-60E only)
  int voided_sleepers = 0;         // 0..4
  double void_depth = 0;           // m
  double rail_bending_factor = 1;  // crossing-zone rail bending stiffness factor
};

struct Range {
  double lo = 0, hi = 0;
  bool log = false;  // searched in log space (stiffness, damping)
};

struct SearchSpace {
  Range ballast_stiffness{10e6, 40e6, true};
  Range ballast_damping{40e3, 160e3, true};
  Range pad_stiffness{30e6, 120e6, true};
  Range pad_damping{3e3, 15e3, true};
  int max_voided_sleepers = 4;
  Range void_depth{0.3e-3, 2.5e-3, false};
  Range rail_bending_factor{0.75, 1.0, false};
  bool pads = false;  // pad_stiffness and pad_damping are searched (EV-60E)

  // The start point: the middle of every range (geometric for log ranges), no voids.
  TrackParameters start(const sim::SimParams& nominal) const;
  Status validate() const;
};

// The search space of a design: pads searched for 'EV-60E'.
SearchSpace search_space_for(const std::string& design);

// Sets the parameters on the simulator's; pads only when the space searches them.
void apply_track_parameters(const TrackParameters& t, const SearchSpace& space, sim::SimParams& params);

// {"ballast_stiffness": ..., ...} as mbs_* params_json (pads only when searched).
std::string track_parameters_json(const TrackParameters& t, const SearchSpace& space);

// Continuous coordinates in [0, 1] (log ranges in log space), in the order ballast stiffness,
// ballast damping, void depth, rail bending factor, then pad stiffness and damping if searched.
// The void count is the integer coordinate, kept apart.
int continuous_dimensions(const SearchSpace& space);
void to_unit(const TrackParameters& t, const SearchSpace& space, std::vector<double>& z);
TrackParameters from_unit(const std::vector<double>& z, int voided_sleepers, const TrackParameters& fixed,
                          const SearchSpace& space);

}  // namespace railcm::calib
