// From a crossing's 3D scan to the 2D cross-section profiles the kinematics and the simulator
// read (the paper's section 2.1.1), in the track frame of conventions.md:
//  1. outliers: points with fewer than `outlier_min_neighbours` others within
//     `outlier_radius` are removed (point-distance tolerance);
//  2. orientation: principal axes, then the top of rail by a trimmed plane fit (heights from
//     it), then the gauge line (the straight running edge of nose and wing rail ahead of the
//     knuckle) by a robust line fit for the longitudinal axis, then the nose tip (x = 0) where
//     surface resumes on the gauge line after the flangeway; the side of the nose fixes y's sign;
//  3. nearest-neighbour interpolation to a 0.1 mm (lateral) x 1 mm (longitudinal) grid; a node
//     whose nearest point is farther than `max_gap` stays empty (holes stay holes);
//  4. two decoupled moving averages, 2 mm laterally then 20 mm longitudinally, over the
//     non-empty nodes only; flanks steeper than `max_lateral_slope` are not running surface;
//  5. a profile every 10 mm, with the nose/wing split on the flangeway's centre line.
// Errors: no points, too few points left, or no recognisable crossing (no gauge line, no
// nose tip, no flangeway), each with a message saying what was not found.
#pragma once

#include <array>
#include <cmath>
#include <vector>

#include "core/geo/crossing_profiles.hpp"
#include "core/geo/point_cloud.hpp"
#include "core/status.hpp"

namespace railcm::geo {

struct ScanOptions {
  double outlier_radius = 0.002;       // m
  int outlier_min_neighbours = 3;
  double grid_dy = 0.0001;             // m, lateral grid
  double grid_dx = 0.001;              // m, longitudinal grid
  double max_gap = 0.0012;             // m, nearest point farther than this: no data
  double lateral_window = 0.002;       // m, moving average
  double longitudinal_window = 0.020;  // m, moving average
  double station = 0.010;              // m, profile spacing
  double gauge_line_y = -0.0325;       // m, where the gauge line lies in the wheel frame
  // The gauge corner passes gauge_reference_depth below the head's flat top this far from the
  // gauge line: 4.69 mm for the 13 mm gauge-corner radius of 60E1 at 3 mm depth.
  double gauge_reference_depth = 0.003;  // m
  double gauge_reference_offset = 0.013 - std::sqrt(0.013 * 0.013 - 0.010 * 0.010);  // m
  double y_begin = -0.080;             // m, lateral extent of the profiles
  double y_end = 0.080;
  double max_lateral_slope = 1.0;      // |dz/dy| above this: flank, not running surface
};

struct ScanResult {
  CrossingProfiles profiles;
  long long points = 0;           // read
  long long outliers = 0;         // removed
  double coverage = 0;            // share of the profiles' running surface with data
  std::vector<double> station_coverage;
  // Scanner-to-track transform: track = rotation * (scanner - origin).
  std::array<double, 9> rotation{};
  std::array<double, 3> origin{};
  double crossing_ratio = 0;      // 1:N from the fitted nose diagonal edge (0 if not fitted)
};

Status process_scan(const PointCloud& cloud, const ScanOptions& options, ScanResult& out);

}  // namespace railcm::geo
