// Wheel profiles: the S1002 standard profile from its sectional definition, and a sampled
// profile type (y, z) for S1002, worn and measured profiles.
// y in m from the taping line, positive towards the field side (flange at negative y, flange
// back at y = -0.070 m); z in m, the radius above the taping-line radius (flange tip +0.028 m).
#pragma once

#include <array>
#include <vector>

#include "core/status.hpp"

namespace railcm::geo {

// S1002 sections A (field side) .. H (flange back), as EN 13715 defines them.
inline constexpr int kS1002SectionCount = 8;

// Lower bound (m) of each section A..H; section A extends to the field side without bound.
// Section k covers [lower[k], lower[k-1]) (k = 0: [lower[0], +inf)).
const std::array<double, kS1002SectionCount>& s1002_section_lower_bounds();

// One section's formula evaluated at y (m), even outside its range (for joint checks), if the
// formula is defined there (the circular sections have a limited domain).
Status s1002_section_z(int section, double y, double& z);

// The S1002 height z(y) (m) for y in [-0.070, +0.065] m (flange back to field-side face).
Status s1002_z(double y, double& z);

inline constexpr double kFlangeBackY = -0.070;   // m, flange back from the taping line
inline constexpr double kFieldFaceY = 0.065;     // m, 135 mm wheel width
inline constexpr double kConeRootY = -0.025;     // m, 45 mm from the flange back
inline constexpr double kConeFieldY = 0.055;     // m, 125 mm from the flange back

// A sampled profile: strictly increasing y, z linear between samples, undefined outside.
struct WheelProfile {
  std::vector<double> y;
  std::vector<double> z;

  // Linear interpolation; NaN outside [y.front(), y.back()].
  double z_at(double position) const;
  Status validate(const char* name) const;
};

// S1002 sampled every `spacing` m over [kFlangeBackY, kFieldFaceY] (both ends included).
Status make_s1002(double spacing, WheelProfile& out);

// phi = (z(-25 mm) - z(+55 mm)) / 0.080 m (the paper's section 3.2), in rad.
Status cone_angle(const WheelProfile& profile, double& phi);

// Flange height: max z minus z at the taping line (y = 0), in m.
Status flange_height(const WheelProfile& profile, double& height);

}  // namespace railcm::geo
