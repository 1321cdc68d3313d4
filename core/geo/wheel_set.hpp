// The set of 19 wheel profiles like the paper's (section 3.2): S1002, 15 worn profiles whose cone
// angles phi spread uniformly over [kWornPhiMin, kWornPhiMax], and 3 hollow-worn ones. The worn
// profiles are S1002 minus smooth, documented material removals (docs/geometry.md); no
// measured profiles are used. Deterministic.
#pragma once

#include <string>
#include <vector>

#include "core/geo/wheel_profile.hpp"
#include "core/status.hpp"

namespace railcm::geo {

inline constexpr int kWornProfileCount = 15;
inline constexpr double kWornPhiMin = 0.035;  // rad
inline constexpr double kWornPhiMax = 0.085;  // rad
inline constexpr double kHollowDepths[3] = {0.0020, 0.0025, 0.0030};  // m
inline constexpr double kHollowCentre = 0.0;                          // m from the taping line
inline constexpr double kHollowHalfWidth = 0.040;                     // m

// The three hollow wheels' grooves: depths, and the centre and half width shared by all three.
// The stored set uses the defaults; other grooves serve studies of hollow wear
// (fixtures/geometry/hollow-groove-sweep, RAILCM_GEO_STUDY_HOLLOW in the geometry study).
struct HollowGrooves {
  double depth[3] = {kHollowDepths[0], kHollowDepths[1], kHollowDepths[2]};  // m
  double centre = kHollowCentre;                                           // m from the taping line
  double half_width = kHollowHalfWidth;                                    // m
};

enum class WheelKind { kNominal, kWorn, kHollow };

struct NamedWheelProfile {
  std::string id;  // "S1002", "WORN01".."WORN15", "HOLLOW1".."HOLLOW3"
  WheelKind kind = WheelKind::kNominal;
  WheelProfile profile;
};

// Tread wear (radius loss, m, >= 0) that changes phi by exactly `cone_change` rad: linear in y
// across the tread (so z(-25 mm) - z(+55 mm) changes by cone_change * 0.080 m) plus a uniform
// depth that keeps the removal non-negative, faded out with a raised-cosine (C1) taper onto the
// flange root (-38..-28 mm) and running on to the field-side face (no false flange).
double tread_wear(double y, double cone_change);

// Hollow wear (m, >= 0): a raised-cosine groove of `depth` at `centre`, zero beyond
// +-half_width. The defaults (the stored set): centred on the taping line (where the wheel runs on
// plain track), 80 mm wide (zero at -40 and +40 mm): the tread becomes concave with a false flange
// on the field side; phi falls by 0.31*depth/0.080 m (wear at -25 mm, none at +55).
double hollow_wear(double y, double depth, double centre = kHollowCentre, double half_width = kHollowHalfWidth);

// S1002 minus `wear(y)` at every sample of `s1002`.
template <class Wear>
WheelProfile worn_profile(const WheelProfile& s1002, Wear wear) {
  WheelProfile out = s1002;
  for (size_t i = 0; i < out.y.size(); ++i) out.z[i] -= wear(out.y[i]);
  return out;
}

// The 19 profiles sampled every `spacing` m: S1002 first, then WORN01..15 with increasing phi
// (kWornPhiMin..kWornPhiMax in equal steps), then HOLLOW1..3 (depths kHollowDepths).
Status make_wheel_set(double spacing, std::vector<NamedWheelProfile>& out, const HollowGrooves& hollow = {});

}  // namespace railcm::geo
