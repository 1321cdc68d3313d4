// Crossing cross-section profiles: what a processed scan yields and what the database stores.
// One lateral profile z(y) per station x (every 10 mm), on a common lateral grid
// y_j = y0 + j*dy (0.1 mm for scans); z NaN where the scan has no surface (holes, flangeway).
// Each station says where the nose ends and the wing rail begins (`split_y`): samples with
// y < split_y belong to the nose, the others to the wing rail; NaN: all wing rail (before the
// nose tip). Track frame as in conventions.md (x = 0 at the nose tip).
#pragma once

#include <vector>

#include "core/geo/crossing_geometry.hpp"
#include "core/status.hpp"

namespace railcm::geo {

struct CrossingProfiles {
  std::vector<double> x;        // m, stations, strictly increasing and equally spaced
  double y0 = 0.0, dy = 0.0;    // m, lateral grid
  int ny = 0;
  std::vector<float> z;         // m, station-major (index s*ny + j), NaN: no surface
  std::vector<double> split_y;  // m, per station; NaN: no nose at this station

  double y(int j) const { return y0 + dy * j; }
  int stations() const { return int(x.size()); }
  Status validate() const;
  // Height (m) at station s and lateral position y by linear interpolation between the two
  // nearest samples (NaN if either is missing or y is off the grid).
  double z_at(int s, double position) const;
  // Which rail carries sample (s, j).
  RailPart part(int s, int j) const;
};

// Samples the parametric surface as a scan's profiles would be: stations every `station`
// m over [x_begin, x_end], lateral grid [y_begin, y_end] every dy. The split is the
// flangeway's centre line (NaN before the nose tip).
Status sample_crossing_profiles(const CrossingGeometry& g, double x_begin, double x_end, double station, double y_begin,
                                double y_end, double dy, CrossingProfiles& out);

// The running surface the kinematics reads: profiles interpolated linearly in x to `dx`
// (a sample is NaN if either neighbouring station lacks it) and taken every
// `lateral_stride`-th lateral sample (the profiles are already smoothed over 2 mm, so 1 mm is
// enough for a 0.46 m wheel). Scan holes up to `fill_length` along the track are bridged by
// linear interpolation along x between data of the same rail (0: holes stay holes): a wheel
// rides on the rail under a hole, not on its absence. The flangeway, a gap of most of a metre
// along x in every lateral column, is never bridged.
Status profiles_to_surface(const CrossingProfiles& profiles, double dx, int lateral_stride, RunningSurface& out,
                           double fill_length = 0.0);

// Height difference (m) between wing rail and nose, z_wing(x, y_wing) - z_nose(x, y_nose), at
// the station nearest x (the paper's Figure 5: heights at representative lateral contact
// positions). Error if x is off the profiles or either height is missing there.
Status nose_wing_height_difference(const CrossingProfiles& profiles, double x, double y_nose, double y_wing,
                                   double& difference);

}  // namespace railcm::geo
