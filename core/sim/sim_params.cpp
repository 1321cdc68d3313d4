#include "core/sim/sim_params.hpp"

#include <cmath>

#include "core/format.hpp"

namespace railcm::sim {
namespace {

// One numeric key: where it lives and which values are physically possible.
struct NumberField {
  const char* key;
  double* (*field)(SimParams&);
  const char* unit;
  double min;
  double max;
  bool min_inclusive;
  bool integer;
  bool optional;  // NaN means "not set, derive it"
};

#define RAILCM_FIELD(expr) [](SimParams& p) -> double* { return &p.expr; }

const NumberField kNumberFields[] = {
    {"speed", RAILCM_FIELD(speed), "m/s", 0, 150, false, false, false},
    {"distance", RAILCM_FIELD(distance), "m", 0, 30, false, false, false},
    {"pad_stiffness", RAILCM_FIELD(pad_stiffness), "N/m", 0, 1e11, false, false, true},
    {"pad_damping", RAILCM_FIELD(pad_damping), "N s/m", 0, 1e8, true, false, true},
    {"ballast_stiffness", RAILCM_FIELD(ballast_stiffness), "N/m per m", 0, 1e10, false, false, false},
    {"ballast_damping", RAILCM_FIELD(ballast_damping), "N s/m per m", 0, 1e8, true, false, false},
    {"void_depth", RAILCM_FIELD(void_depth), "m", 0, 0.05, true, false, false},
    {"void_center", RAILCM_FIELD(void_center), "m", -1e3, 1e3, true, false, true},
    {"rail_bending_factor", RAILCM_FIELD(rail_bending_factor), "", 0, 10, false, false, false},
    {"sleeper_spacing", RAILCM_FIELD(sleeper_spacing), "m", 0.3, 1.0, true, false, false},
    {"sleeper_mass", RAILCM_FIELD(sleeper_mass), "kg/m", 0, 2000, false, false, false},
    {"crossing_start", RAILCM_FIELD(crossing_start), "m", -1e3, 1e3, true, false, false},
    {"crossing_end", RAILCM_FIELD(crossing_end), "m", -1e3, 1e3, true, false, false},
    {"crossing_ratio", RAILCM_FIELD(crossing_ratio), "", 5, 100, true, false, false},
    {"dip_angle", RAILCM_FIELD(dip_angle), "rad", -0.2, 0.2, true, false, false},
    {"dip_position", RAILCM_FIELD(dip_position), "m", -1e3, 1e3, true, false, false},
    {"dip_length", RAILCM_FIELD(dip_length), "m", 0, 5, false, false, false},
    {"dip_blend", RAILCM_FIELD(dip_blend), "m", 0, 5, true, false, false},
    {"dip_rounding", RAILCM_FIELD(dip_rounding), "m", 0, 5, true, false, false},
    {"sensor_position", RAILCM_FIELD(sensor_position), "m", -1e3, 1e3, true, false, false},
    {"sensor_lateral", RAILCM_FIELD(sensor_lateral), "m", -5, 10, true, false, false},
    {"output_rate", RAILCM_FIELD(output_rate), "Hz", 0, 1e6, false, false, false},
    {"antialias_cutoff", RAILCM_FIELD(antialias_cutoff), "Hz", 0, 1e6, false, false, true},
    {"sensor_range", RAILCM_FIELD(sensor_range), "m/s^2", 0, 1e6, true, false, false},
    {"time_step", RAILCM_FIELD(time_step), "s", 0, 1e-3, false, false, false},
    {"element_length", RAILCM_FIELD(element_length), "m", 0.01, 0.3, true, false, false},
    {"sleeper_element_length", RAILCM_FIELD(sleeper_element_length), "m", 0.02, 0.5, true, false, false},
    {"hht_alpha", RAILCM_FIELD(hht_alpha), "", -1.0 / 3.0, 0, true, false, false},
    {"wheel_radius", RAILCM_FIELD(vehicle.wheel_radius), "m", 0.2, 1.0, true, false, false},
    {"wheelset_mass", RAILCM_FIELD(vehicle.wheelset_mass), "kg", 0, 5000, false, false, false},
    {"wheelset_roll_inertia", RAILCM_FIELD(vehicle.wheelset_roll_inertia), "kg m^2", 0, 1e4, false, false, false},
    {"axle_load", RAILCM_FIELD(vehicle.axle_load), "kg", 0, 40000, false, false, false},
    {"axle_spacing", RAILCM_FIELD(vehicle.axle_spacing), "m", 1.0, 4.0, true, false, false},
    {"bogie_mass", RAILCM_FIELD(vehicle.bogie_mass), "kg", 0, 1e4, false, false, false},
    {"bogie_pitch_inertia", RAILCM_FIELD(vehicle.bogie_pitch_inertia), "kg m^2", 0, 1e5, false, false, false},
    {"bogie_roll_inertia", RAILCM_FIELD(vehicle.bogie_roll_inertia), "kg m^2", 0, 1e5, false, false, false},
    {"primary_stiffness", RAILCM_FIELD(vehicle.primary_stiffness), "N/m", 0, 1e9, false, false, false},
    {"primary_damping", RAILCM_FIELD(vehicle.primary_damping), "N s/m", 0, 1e7, true, false, false},
    {"max_dofs", RAILCM_FIELD(limits.max_dofs), "", 1, 1e7, true, true, false},
    // Ceilings (docs/simulator.md, "Run limits"): kMaxStepsCeiling, kMaxSecondsCeiling.
    {"max_steps", RAILCM_FIELD(limits.max_steps), "", 1, kMaxStepsCeiling, true, true, false},
    {"max_seconds", RAILCM_FIELD(limits.max_seconds), "s", 0, kMaxSecondsCeiling, false, false, false},
};

struct IntField {
  const char* key;
  int* (*field)(SimParams&);
  int min;
  int max;
};

const IntField kIntFields[] = {
    {"voided_sleepers", [](SimParams& p) -> int* { return &p.voided_sleepers; }, 0, 4},
    {"n_sleepers", [](SimParams& p) -> int* { return &p.n_sleepers; }, 9, 301},
};

struct TextField {
  const char* key;
  std::string* (*field)(SimParams&);
  std::vector<std::string> allowed;
};

const TextField kTextFields[] = {
    {"move", [](SimParams& p) { return &p.move; }, {"facing", "trailing"}},
    {"track", [](SimParams& p) { return &p.track; }, {"crossing", "plain"}},
    {"design", [](SimParams& p) { return &p.design; }, {"UIC60", "EV-60E"}},
    {"contact", [](SimParams& p) { return &p.contact; }, {"hertz", "linear"}},
    {"rail_beam", [](SimParams& p) { return &p.rail_beam; }, {"timoshenko", "euler-bernoulli"}},
    {"sleeper_model", [](SimParams& p) { return &p.sleeper_model; }, {"beam", "rigid"}},
};

std::string range_text(const NumberField& f) {
  std::string lo = f.min_inclusive ? ">= " : "> ";
  std::string unit = *f.unit ? std::string(" ") + f.unit : "";
  return lo + fmt_num(f.min) + unit + " and <= " + fmt_num(f.max) + unit;
}

Status check_number(const NumberField& f, double v) {
  const std::string unit = *f.unit ? std::string(" ") + f.unit : "";
  if (std::isnan(v) && f.optional) return Status::Ok();
  if (!std::isfinite(v)) return Status::Error(std::string(f.key) + " = " + fmt_num(v) + " is not a finite number");
  const bool low_ok = f.min_inclusive ? v >= f.min : v > f.min;
  if (!low_ok || v > f.max) {
    return Status::Error(std::string(f.key) + " = " + fmt_num(v) + unit + " is outside the possible range (" +
                         range_text(f) + ")");
  }
  if (f.integer && v != std::floor(v)) {
    return Status::Error(std::string(f.key) + " = " + fmt_num(v) + " must be a whole number");
  }
  return Status::Ok();
}

Status check_int(const IntField& f, int v) {
  if (v < f.min || v > f.max) {
    return Status::Error(std::string(f.key) + " = " + std::to_string(v) + " is outside the possible range (" +
                         std::to_string(f.min) + " to " + std::to_string(f.max) + ")");
  }
  return Status::Ok();
}

std::string allowed_text(const TextField& f) {
  std::string s;
  for (size_t i = 0; i < f.allowed.size(); ++i) s += (i ? ", '" : "'") + f.allowed[i] + "'";
  return s;
}

}  // namespace

double SimParams::pad_stiffness_value() const {
  if (!std::isnan(pad_stiffness)) return pad_stiffness;
  return design == "EV-60E" ? 60e6 : 1200e6;
}
double SimParams::pad_damping_value() const {
  if (!std::isnan(pad_damping)) return pad_damping;
  return design == "EV-60E" ? 6e3 : 25e3;
}
double SimParams::void_center_value() const { return std::isnan(void_center) ? dip_position : void_center; }
double SimParams::antialias_cutoff_value() const {
  return std::isnan(antialias_cutoff) ? 0.4 * output_rate : antialias_cutoff;
}

Status SimParams::validate() const {
  SimParams copy = *this;
  for (const NumberField& f : kNumberFields) RAILCM_RETURN_IF_ERROR(check_number(f, *f.field(copy)));
  for (const IntField& f : kIntFields) RAILCM_RETURN_IF_ERROR(check_int(f, *f.field(copy)));
  for (const TextField& f : kTextFields) {
    const std::string& v = *f.field(copy);
    bool found = false;
    for (const auto& a : f.allowed) found = found || a == v;
    if (!found) return Status::Error(std::string(f.key) + " = '" + v + "' is not one of " + allowed_text(f));
  }
  // Cross-field checks.
  if (crossing_end <= crossing_start) {
    return Status::Error("crossing_end = " + fmt_num(crossing_end) + " m must be greater than crossing_start = " +
                         fmt_num(crossing_start) + " m");
  }
  if (dip_blend > dip_length) {
    return Status::Error("dip_blend = " + fmt_num(dip_blend) + " m must not exceed dip_length = " +
                         fmt_num(dip_length) + " m");
  }
  if (dip_rounding > dip_length) {
    return Status::Error("dip_rounding = " + fmt_num(dip_rounding) + " m must not exceed dip_length = " +
                         fmt_num(dip_length) + " m");
  }
  const double nyquist = 0.5 * output_rate;
  if (antialias_cutoff_value() >= nyquist) {
    return Status::Error("antialias_cutoff = " + fmt_num(antialias_cutoff_value()) +
                         " Hz is at or above the Nyquist frequency " + fmt_num(nyquist) + " Hz of output_rate");
  }
  if (output_rate < 600) {
    return Status::Error("output_rate = " + fmt_num(output_rate) +
                         " Hz is too low for the 250 Hz low-pass of the summaries (needs > 600 Hz)");
  }
  if (time_step * output_rate > 0.25) {
    return Status::Error("time_step = " + fmt_num(time_step) + " s is too coarse for output_rate = " +
                         fmt_num(output_rate) + " Hz (needs time_step <= 1/(4 output_rate) = " +
                         fmt_num(0.25 / output_rate) + " s)");
  }
  if (element_length > sleeper_spacing) {
    return Status::Error("element_length = " + fmt_num(element_length) + " m must not exceed sleeper_spacing = " +
                         fmt_num(sleeper_spacing) + " m");
  }
  const double body = 2 * vehicle.axle_load - 2 * vehicle.wheelset_mass - vehicle.bogie_mass;
  if (body < 0) {
    return Status::Error("axle_load = " + fmt_num(vehicle.axle_load) +
                         " kg is too small to carry the wheelsets and bogie frame (car body share " +
                         fmt_num(body) + " kg)");
  }
  if (vehicle.primary_half_spacing <= 0 || vehicle.contact_half_spacing <= 0) {
    return Status::Error("vehicle lateral spacings must be > 0");
  }
  return Status::Ok();
}

Status set_param(SimParams& params, std::string_view key, double value) {
  for (const NumberField& f : kNumberFields) {
    if (key == f.key) {
      if (std::isnan(value) && f.optional) {
        *f.field(params) = value;
        return Status::Ok();
      }
      RAILCM_RETURN_IF_ERROR(check_number(f, value));
      *f.field(params) = value;
      return Status::Ok();
    }
  }
  for (const IntField& f : kIntFields) {
    if (key == f.key) {
      if (!std::isfinite(value) || value != std::floor(value)) {
        return Status::Error(std::string(f.key) + " = " + fmt_num(value) + " must be a whole number");
      }
      if (value < f.min || value > f.max) {
        return Status::Error(std::string(f.key) + " = " + fmt_num(value) + " is outside the possible range (" +
                             std::to_string(f.min) + " to " + std::to_string(f.max) + ")");
      }
      *f.field(params) = static_cast<int>(value);
      return Status::Ok();
    }
  }
  for (const TextField& f : kTextFields) {
    if (key == f.key) {
      return Status::Error(std::string(f.key) + " expects text (one of " + allowed_text(f) + "), got the number " +
                           fmt_num(value));
    }
  }
  return Status::Error("unknown simulator parameter '" + std::string(key) + "'");
}

Status set_param(SimParams& params, std::string_view key, std::string_view value) {
  for (const TextField& f : kTextFields) {
    if (key == f.key) {
      for (const auto& a : f.allowed) {
        if (value == a) {
          *f.field(params) = a;
          return Status::Ok();
        }
      }
      return Status::Error(std::string(f.key) + " = '" + std::string(value) + "' is not one of " + allowed_text(f));
    }
  }
  for (const NumberField& f : kNumberFields) {
    if (key == f.key) return Status::Error(std::string(f.key) + " expects a number, got the text '" + std::string(value) + "'");
  }
  for (const IntField& f : kIntFields) {
    if (key == f.key) return Status::Error(std::string(f.key) + " expects a whole number, got the text '" + std::string(value) + "'");
  }
  return Status::Error("unknown simulator parameter '" + std::string(key) + "'");
}

const std::vector<std::string>& sim_param_keys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> k;
    for (const TextField& f : kTextFields) k.push_back(f.key);
    for (const NumberField& f : kNumberFields) k.push_back(f.key);
    for (const IntField& f : kIntFields) k.push_back(f.key);
    return k;
  }();
  return keys;
}

}  // namespace railcm::sim
