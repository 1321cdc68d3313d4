#include "core/calib/params_text.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "core/io/json_object.hpp"

namespace railcm::calib {
namespace {

struct NumberField {
  const char* key;
  double (*get)(const sim::SimParams&);
};
struct TextField {
  const char* key;
  const std::string& (*get)(const sim::SimParams&);
};

#define RAILCM_NUM(key, expr) {key, [](const sim::SimParams& p) -> double { return static_cast<double>(p.expr); }}
const NumberField kNumbers[] = {
    RAILCM_NUM("speed", speed), RAILCM_NUM("distance", distance),
    RAILCM_NUM("pad_stiffness", pad_stiffness), RAILCM_NUM("pad_damping", pad_damping),
    RAILCM_NUM("ballast_stiffness", ballast_stiffness), RAILCM_NUM("ballast_damping", ballast_damping),
    RAILCM_NUM("voided_sleepers", voided_sleepers), RAILCM_NUM("void_depth", void_depth),
    RAILCM_NUM("void_center", void_center), RAILCM_NUM("rail_bending_factor", rail_bending_factor),
    RAILCM_NUM("n_sleepers", n_sleepers), RAILCM_NUM("sleeper_spacing", sleeper_spacing),
    RAILCM_NUM("sleeper_mass", sleeper_mass), RAILCM_NUM("crossing_start", crossing_start),
    RAILCM_NUM("crossing_end", crossing_end), RAILCM_NUM("crossing_ratio", crossing_ratio),
    RAILCM_NUM("dip_angle", dip_angle), RAILCM_NUM("dip_position", dip_position),
    RAILCM_NUM("dip_length", dip_length), RAILCM_NUM("dip_blend", dip_blend),
    RAILCM_NUM("dip_rounding", dip_rounding), RAILCM_NUM("sensor_position", sensor_position),
    RAILCM_NUM("sensor_lateral", sensor_lateral), RAILCM_NUM("output_rate", output_rate),
    RAILCM_NUM("antialias_cutoff", antialias_cutoff), RAILCM_NUM("sensor_range", sensor_range),
    RAILCM_NUM("time_step", time_step), RAILCM_NUM("element_length", element_length),
    RAILCM_NUM("sleeper_element_length", sleeper_element_length), RAILCM_NUM("hht_alpha", hht_alpha),
    RAILCM_NUM("wheel_radius", vehicle.wheel_radius), RAILCM_NUM("wheelset_mass", vehicle.wheelset_mass),
    RAILCM_NUM("wheelset_roll_inertia", vehicle.wheelset_roll_inertia),
    RAILCM_NUM("axle_load", vehicle.axle_load), RAILCM_NUM("axle_spacing", vehicle.axle_spacing),
    RAILCM_NUM("bogie_mass", vehicle.bogie_mass), RAILCM_NUM("bogie_pitch_inertia", vehicle.bogie_pitch_inertia),
    RAILCM_NUM("bogie_roll_inertia", vehicle.bogie_roll_inertia),
    RAILCM_NUM("primary_stiffness", vehicle.primary_stiffness),
    RAILCM_NUM("primary_damping", vehicle.primary_damping), RAILCM_NUM("max_dofs", limits.max_dofs),
    RAILCM_NUM("max_steps", limits.max_steps), RAILCM_NUM("max_seconds", limits.max_seconds),
};
#undef RAILCM_NUM

#define RAILCM_TEXT(key, field) {key, [](const sim::SimParams& p) -> const std::string& { return p.field; }}
const TextField kTexts[] = {
    RAILCM_TEXT("move", move), RAILCM_TEXT("track", track), RAILCM_TEXT("design", design),
    RAILCM_TEXT("contact", contact), RAILCM_TEXT("rail_beam", rail_beam),
    RAILCM_TEXT("sleeper_model", sleeper_model),
};
#undef RAILCM_TEXT

// The shortest text that reads back as the same double.
std::string number_text(double x) {
  char buffer[40];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, x);
  return std::string(buffer, r.ptr);
}

bool same(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

}  // namespace

std::string params_json(const sim::SimParams& params, bool only_changed) {
  const sim::SimParams defaults;
  std::string out = "{";
  auto add = [&](const char* key, const std::string& value) {
    if (out.size() > 1) out += ",";
    out += "\"";
    out += key;
    out += "\":" + value;
  };
  for (const TextField& f : kTexts) {
    if (only_changed && f.get(params) == f.get(defaults)) continue;
    add(f.key, "\"" + f.get(params) + "\"");
  }
  for (const NumberField& f : kNumbers) {
    const double value = f.get(params);
    if (std::isnan(value)) continue;  // not set: derived from other fields
    if (only_changed && same(value, f.get(defaults))) continue;
    add(f.key, number_text(value));
  }
  return out + "}";
}

Status apply_params_json(std::string_view json, sim::SimParams& params) {
  std::vector<JsonMember> members;
  RAILCM_RETURN_IF_ERROR(parse_flat_json_object(json, members));
  for (const JsonMember& m : members) RAILCM_RETURN_IF_ERROR(apply_param(m, params));
  return Status::Ok();
}

Status apply_param(const JsonMember& m, sim::SimParams& params) {
  if (const auto* number = std::get_if<double>(&m.value)) return sim::set_param(params, m.key, *number);
  if (const auto* text = std::get_if<std::string>(&m.value)) return sim::set_param(params, m.key, std::string_view(*text));
  return Status::Error("key \"" + m.key + "\" must be a number or a string");
}

std::string fnv1a_hex(std::string_view bytes) {
  std::uint64_t h = 14695981039346656037ull;  // the FNV-1a 64 offset basis
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  char buffer[20];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(h));
  return buffer;
}

std::string run_input_hash(const sim::SimParams& params, const sim::SimExcitation& excitation,
                           std::string_view label) {
  std::string text = params_json(params, false);
  text += "|";
  text += label;
  for (const auto& wheelset : excitation.wheel) {
    for (const sim::WheelTrajectory& w : wheelset) {
      text += "|";
      for (size_t k = 0; k < w.x.size(); ++k) text += number_text(w.x[k]) + "," + number_text(w.z[k]) + ";";
    }
  }
  return fnv1a_hex(text);
}

}  // namespace railcm::calib
