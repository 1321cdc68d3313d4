// SimParams as a flat JSON object (the mbs_* params_json keys) and a stable hash of a run's
// inputs, so that a stored run can be matched against the inputs it would be recomputed from.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/io/json_object.hpp"
#include "core/sim/sim_params.hpp"
#include "core/sim/wheel_trajectory.hpp"
#include "core/status.hpp"

namespace railcm::calib {

// Every parameter (or, with only_changed, those differing from SimParams{}) as
// {"key": value, ...} in sim_param_keys() order, numbers in their shortest round-trip form, so that
// applying it with apply_params_json to SimParams{} gives the same parameters back.
std::string params_json(const sim::SimParams& params, bool only_changed);

// Applies a flat JSON object of simulator keys on top of params (set_param per member).
// Errors name the key.
Status apply_params_json(std::string_view json, sim::SimParams& params);
// One member of such an object: set_param with its number or text; another value is an error
// naming the key.
Status apply_param(const JsonMember& member, sim::SimParams& params);

// 64-bit FNV-1a, as 16 hex digits.
std::string fnv1a_hex(std::string_view bytes);

// The hash of a run's inputs: every parameter, the excitation samples and a label (the wheel).
std::string run_input_hash(const sim::SimParams& params, const sim::SimExcitation& excitation,
                           std::string_view label);

}  // namespace railcm::calib
