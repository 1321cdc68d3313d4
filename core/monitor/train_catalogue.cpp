#include "core/monitor/train_catalogue.hpp"

#include <algorithm>
#include <cmath>

#include "core/format.hpp"

namespace railcm {
namespace {

bool positive_finite(double x) { return std::isfinite(x) && x > 0; }

std::string count_range(int lo, int hi) {
  std::string range = "[";  // not "[" + std::to_string(lo): GCC 12 warns falsely (-Wrestrict) on it
  range += std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return range;
}

}  // namespace

Status TrainCatalogue::add_vehicle(VehicleType v) {
  const std::string what = "vehicle type " + quoted_excerpt(v.id);
  if (v.id.empty()) return Status::Error("a vehicle type needs an id");
  if (vehicle_index(v.id) >= 0) return Status::Error(what + " is listed twice");
  if (vehicles_.size() >= static_cast<size_t>(kMaxCatalogueVehicles)) {
    return Status::Error("more than " + std::to_string(kMaxCatalogueVehicles) + " vehicle types");
  }
  if (!positive_finite(v.length) || v.length > 1000) {
    return Status::Error(what + ": length = " + fmt_num(v.length) + " m must be > 0 and at most 1000 m");
  }
  if (!positive_finite(v.axle_load)) return Status::Error(what + ": axle_load = " + fmt_num(v.axle_load) + " N must be > 0");
  if (v.axles.size() < 2 || v.axles.size() > static_cast<size_t>(kMaxVehicleAxles)) {
    return Status::Error(what + ": has " + std::to_string(v.axles.size()) + " axles, expected 2 to " +
                         std::to_string(kMaxVehicleAxles));
  }
  for (size_t j = 0; j < v.axles.size(); ++j) {
    const double p = v.axles[j];
    if (!std::isfinite(p) || p < 0 || p > v.length) {
      return Status::Error(what + ": axle " + std::to_string(j + 1) + " at " + fmt_num(p) + " m is outside [0, " +
                           fmt_num(v.length) + "] m");
    }
    // Axles closer than a wheel's diameter cannot exist, and could not be told apart.
    if (j > 0 && !(p - v.axles[j - 1] >= 1.0)) {
      return Status::Error(what + ": axle " + std::to_string(j + 1) + " at " + fmt_num(p) + " m is less than 1 m behind axle " +
                           std::to_string(j) + " at " + fmt_num(v.axles[j - 1]) + " m (ascending, at least 1 m apart)");
    }
  }
  vehicles_.push_back(std::move(v));
  return Status::Ok();
}

Status TrainCatalogue::add_train(const TrainTypeRow& row) {
  const std::string what = "train type " + quoted_excerpt(row.id);
  if (row.id.empty()) return Status::Error("a train type needs an id");
  if (row.id == "unknown") return Status::Error("'unknown' is what an unrecognised train is called: not a train type id");
  if (train_index(row.id) >= 0) return Status::Error(what + " is listed twice");
  if (trains_.size() >= static_cast<size_t>(kMaxCatalogueTrains)) {
    return Status::Error("more than " + std::to_string(kMaxCatalogueTrains) + " train types");
  }
  TrainType t;
  t.id = row.id;
  t.category = row.category;
  if (!(row.min_units >= 1 && row.min_units <= row.max_units && row.max_units <= kMaxUnits)) {
    return Status::Error(what + ": units " + count_range(row.min_units, row.max_units) + " must lie within [1, " +
                         std::to_string(kMaxUnits) + "], the first at most the second");
  }
  t.min_units = row.min_units, t.max_units = row.max_units;
  if (row.groups.empty() || row.groups.size() > static_cast<size_t>(kMaxGroupsPerUnit)) {
    return Status::Error(what + ": has " + std::to_string(row.groups.size()) + " groups, expected 1 to " +
                         std::to_string(kMaxGroupsPerUnit));
  }
  for (size_t g = 0; g < row.groups.size(); ++g) {
    const auto& in = row.groups[g];
    const std::string group = what + ", group " + std::to_string(g + 1);
    if (!(in.min_count >= 1 && in.min_count <= in.max_count && in.max_count <= kMaxGroupCount)) {
      return Status::Error(group + ": count " + count_range(in.min_count, in.max_count) + " must lie within [1, " +
                           std::to_string(kMaxGroupCount) + "], the first at most the second");
    }
    if (in.vehicles.empty() || in.vehicles.size() > static_cast<size_t>(kMaxGroupVehicles)) {
      return Status::Error(group + ": names " + std::to_string(in.vehicles.size()) + " vehicle types, expected 1 to " +
                           std::to_string(kMaxGroupVehicles));
    }
    VehicleGroup out{{}, in.min_count, in.max_count};
    for (const std::string& id : in.vehicles) {
      const int k = vehicle_index(id);
      if (k < 0) return Status::Error(group + ": vehicle type " + quoted_excerpt(id) + " is not in vehicle_types");
      out.vehicles.push_back(k);
    }
    t.groups.push_back(std::move(out));
  }
  long long slots = 0;
  for (const VehicleGroup& g : t.groups) {
    long long axles = 0;
    for (int k : g.vehicles) axles += static_cast<long long>(vehicles_[k].axles.size());
    slots += 2 * axles * (g.max_count <= kMaxCountedGroup ? g.max_count : 1);
  }
  if (slots > kMaxTrainSlots) {
    return Status::Error(what + ": its formation makes " + std::to_string(slots) + " axle slots to read, at most " +
                         std::to_string(kMaxTrainSlots) + " (fewer alternatives, or groups of more than " +
                         std::to_string(kMaxCountedGroup) + " vehicles)");
  }
  if (row.reference_vehicle.empty() != row.reference_bogie.empty()) {
    return Status::Error(what + ": reference_vehicle and reference_bogie go together (both or neither)");
  }
  if (!row.reference_vehicle.empty()) {
    t.reference_vehicle = vehicle_index(row.reference_vehicle);
    const bool in_formation = std::any_of(t.groups.begin(), t.groups.end(), [&](const VehicleGroup& g) {
      return std::find(g.vehicles.begin(), g.vehicles.end(), t.reference_vehicle) != g.vehicles.end();
    });
    if (t.reference_vehicle < 0 || !in_formation) {
      return Status::Error(what + ": reference_vehicle " + quoted_excerpt(row.reference_vehicle) +
                           " is not one of its formation's vehicle types");
    }
    if (row.reference_bogie == "front") t.reference_bogie = ReferenceBogie::kFront;
    else if (row.reference_bogie == "rear") t.reference_bogie = ReferenceBogie::kRear;
    else return Status::Error(what + ": reference_bogie " + quoted_excerpt(row.reference_bogie) + " is not 'front' or 'rear'");
  }
  if (!positive_finite(row.max_speed) || row.max_speed > 150) {
    return Status::Error(what + ": max_speed = " + fmt_num(row.max_speed) + " m/s must be > 0 and at most 150 m/s");
  }
  t.max_speed = row.max_speed;
  trains_.push_back(std::move(t));
  return Status::Ok();
}

bool same_axles(const VehicleType& a, const VehicleType& b, bool mirrored, double within) {
  const size_t n = a.axles.size();
  if (b.axles.size() != n || std::fabs(a.length - b.length) > within) return false;
  for (size_t j = 0; j < n; ++j) {
    const double other = mirrored ? b.length - b.axles[n - 1 - j] : b.axles[j];
    if (std::fabs(a.axles[j] - other) > within) return false;
  }
  return true;
}

bool unit_is_palindrome(const TrainType& type, const TrainCatalogue& catalogue) {
  auto symmetric = [&](int k) {
    return same_axles(catalogue.vehicles()[k], catalogue.vehicles()[k], true, kIndistinguishableAxles);
  };
  const size_t groups = type.groups.size();
  for (size_t g = 0; g < groups; ++g) {
    const VehicleGroup& a = type.groups[g];
    const VehicleGroup& b = type.groups[groups - 1 - g];
    if (a.vehicles != b.vehicles || a.min_count != b.min_count || a.max_count != b.max_count) return false;
    if (!std::all_of(a.vehicles.begin(), a.vehicles.end(), symmetric)) return false;
  }
  return true;
}

int TrainCatalogue::vehicle_index(std::string_view id) const {
  for (size_t k = 0; k < vehicles_.size(); ++k) {
    if (vehicles_[k].id == id) return static_cast<int>(k);
  }
  return -1;
}

int TrainCatalogue::train_index(std::string_view id) const {
  for (size_t k = 0; k < trains_.size(); ++k) {
    if (trains_[k].id == id) return static_cast<int>(k);
  }
  return -1;
}

}  // namespace railcm
