#include "core/geo/wheel_set.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

namespace railcm::geo {
namespace {

// 0 below a, 1 above b, raised cosine between: C1 so the worn profile keeps S1002's smoothness.
double rise(double y, double a, double b) {
  if (y <= a) return 0.0;
  if (y >= b) return 1.0;
  return 0.5 * (1.0 - std::cos(std::numbers::pi * (y - a) / (b - a)));
}

constexpr double kTreadCentre = 0.015;  // m, midway between the cone reference points
constexpr double kBaseDepth = 0.0003;   // m, uniform wear added to every tread-worn profile

}  // namespace

double tread_wear(double y, double cone_change) {
  // Faded onto the flange root only: the removal runs on to the field-side face, since a raised,
  // unworn field edge (a false flange) is what makes a profile hollow-worn, not regularly worn.
  const double window = rise(y, -0.038, -0.028);
  // 0.055 m bounds |y - centre| up to the face (+0.065 m), so the linear part never adds material.
  const double depth = kBaseDepth + std::abs(cone_change) * 0.055;
  // Removing more at the field side (larger y) raises z(-25) - z(55): phi grows by cone_change.
  return window * (depth + cone_change * (y - kTreadCentre));
}

double hollow_wear(double y, double depth, double centre, double half_width) {
  const double u = (y - centre) / half_width;
  if (std::abs(u) >= 1.0) return 0.0;
  return depth * 0.5 * (1.0 + std::cos(std::numbers::pi * u));
}

Status make_wheel_set(double spacing, std::vector<NamedWheelProfile>& out, const HollowGrooves& hollow) {
  WheelProfile s1002;
  RAILCM_RETURN_IF_ERROR(make_s1002(spacing, s1002));
  double phi0 = 0.0;
  RAILCM_RETURN_IF_ERROR(cone_angle(s1002, phi0));
  out.clear();
  out.push_back({"S1002", WheelKind::kNominal, s1002});
  for (int k = 0; k < kWornProfileCount; ++k) {
    const double phi = kWornPhiMin + (kWornPhiMax - kWornPhiMin) * double(k) / double(kWornProfileCount - 1);
    const double change = phi - phi0;
    char id[16];
    std::snprintf(id, sizeof id, "WORN%02d", k + 1);
    out.push_back({id, WheelKind::kWorn, worn_profile(s1002, [change](double y) { return tread_wear(y, change); })});
  }
  for (int k = 0; k < 3; ++k) {
    const double depth = hollow.depth[k], centre = hollow.centre, half = hollow.half_width;
    out.push_back({"HOLLOW" + std::to_string(k + 1), WheelKind::kHollow,
                   worn_profile(s1002, [=](double y) { return hollow_wear(y, depth, centre, half); })});
  }
  return Status::Ok();
}

}  // namespace railcm::geo
