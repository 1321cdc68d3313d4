#include "core/calib/track_parameters.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/format.hpp"

namespace railcm::calib {
namespace {

double unit_of(double v, const Range& r) {
  const double u = r.log ? std::log(v / r.lo) / std::log(r.hi / r.lo) : (v - r.lo) / (r.hi - r.lo);
  return std::clamp(u, 0.0, 1.0);
}

double value_of(double u, const Range& r) {
  u = std::clamp(u, 0.0, 1.0);
  return r.log ? r.lo * std::pow(r.hi / r.lo, u) : r.lo + u * (r.hi - r.lo);
}

Status check(const Range& r, const char* name) {
  if (!(r.hi > r.lo) || (r.log && !(r.lo > 0))) {
    return Status::Error(std::string("search range of ") + name + " [" + fmt_num(r.lo) + ", " + fmt_num(r.hi) +
                         "] is empty" + (r.log ? " or not positive" : ""));
  }
  return Status::Ok();
}

std::string num(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", x);
  return buffer;
}

}  // namespace

TrackParameters SearchSpace::start(const sim::SimParams& nominal) const {
  TrackParameters t;
  t.ballast_stiffness = value_of(0.5, ballast_stiffness);
  t.ballast_damping = value_of(0.5, ballast_damping);
  t.pad_stiffness = pads ? value_of(0.5, pad_stiffness) : nominal.pad_stiffness_value();
  t.pad_damping = pads ? value_of(0.5, pad_damping) : nominal.pad_damping_value();
  t.voided_sleepers = 0;
  t.void_depth = value_of(0.5, void_depth);
  t.rail_bending_factor = value_of(0.5, rail_bending_factor);
  return t;
}

Status SearchSpace::validate() const {
  RAILCM_RETURN_IF_ERROR(check(ballast_stiffness, "ballast_stiffness"));
  RAILCM_RETURN_IF_ERROR(check(ballast_damping, "ballast_damping"));
  RAILCM_RETURN_IF_ERROR(check(pad_stiffness, "pad_stiffness"));
  RAILCM_RETURN_IF_ERROR(check(pad_damping, "pad_damping"));
  RAILCM_RETURN_IF_ERROR(check(void_depth, "void_depth"));
  RAILCM_RETURN_IF_ERROR(check(rail_bending_factor, "rail_bending_factor"));
  if (max_voided_sleepers < 0 || max_voided_sleepers > 4) {
    return Status::Error("max_voided_sleepers = " + std::to_string(max_voided_sleepers) + " must be 0..4");
  }
  return Status::Ok();
}

SearchSpace search_space_for(const std::string& design) {
  SearchSpace s;
  s.pads = design == "EV-60E";
  return s;
}

void apply_track_parameters(const TrackParameters& t, const SearchSpace& space, sim::SimParams& p) {
  p.ballast_stiffness = t.ballast_stiffness;
  p.ballast_damping = t.ballast_damping;
  if (space.pads) {
    p.pad_stiffness = t.pad_stiffness;
    p.pad_damping = t.pad_damping;
  }
  p.voided_sleepers = t.voided_sleepers;
  p.void_depth = t.void_depth;
  p.rail_bending_factor = t.rail_bending_factor;
}

std::string track_parameters_json(const TrackParameters& t, const SearchSpace& space) {
  std::string s = "{\"ballast_stiffness\":" + num(t.ballast_stiffness) + ",\"ballast_damping\":" +
                  num(t.ballast_damping);
  if (space.pads) s += ",\"pad_stiffness\":" + num(t.pad_stiffness) + ",\"pad_damping\":" + num(t.pad_damping);
  s += ",\"voided_sleepers\":" + std::to_string(t.voided_sleepers) + ",\"void_depth\":" + num(t.void_depth) +
       ",\"rail_bending_factor\":" + num(t.rail_bending_factor) + "}";
  return s;
}

int continuous_dimensions(const SearchSpace& space) { return space.pads ? 6 : 4; }

void to_unit(const TrackParameters& t, const SearchSpace& space, std::vector<double>& z) {
  z = {unit_of(t.ballast_stiffness, space.ballast_stiffness), unit_of(t.ballast_damping, space.ballast_damping),
       unit_of(t.void_depth, space.void_depth), unit_of(t.rail_bending_factor, space.rail_bending_factor)};
  if (space.pads) {
    z.push_back(unit_of(t.pad_stiffness, space.pad_stiffness));
    z.push_back(unit_of(t.pad_damping, space.pad_damping));
  }
}

TrackParameters from_unit(const std::vector<double>& z, int voided_sleepers, const TrackParameters& fixed,
                          const SearchSpace& space) {
  TrackParameters t = fixed;
  t.ballast_stiffness = value_of(z[0], space.ballast_stiffness);
  t.ballast_damping = value_of(z[1], space.ballast_damping);
  t.void_depth = value_of(z[2], space.void_depth);
  t.rail_bending_factor = value_of(z[3], space.rail_bending_factor);
  if (space.pads) {
    t.pad_stiffness = value_of(z[4], space.pad_stiffness);
    t.pad_damping = value_of(z[5], space.pad_damping);
  }
  t.voided_sleepers = voided_sleepers;
  return t;
}

}  // namespace railcm::calib
