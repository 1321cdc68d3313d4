// The train types a recogniser knows: vehicles as lists of axles, and train types as units of
// vehicle groups (the catalogue tables vehicle_types and train_types, sql/migrations/013).
// A vehicle is anything that never separates in service: a car, a locomotive, a wagon, or a
// whole articulated unit. A train type is a unit, repeated `min_units` to `max_units` times
// (units coupled, each either way round); a unit is its groups in order; a group is `min_count`
// to `max_count` vehicles in a row, each any of the group's vehicle types.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/status.hpp"

namespace railcm {

struct VehicleType {
  std::string id;
  double length = 0;           // m over couplers or buffers
  std::vector<double> axles;   // m from the front end, ascending, within [0, length]
  double axle_load = 0;        // N, nominal
};

struct VehicleGroup {
  std::vector<int> vehicles;   // indices into TrainCatalogue::vehicles()
  int min_count = 1, max_count = 1;
};

enum class ReferenceBogie { kNone, kFront, kRear };

struct TrainType {
  std::string id;
  std::string category;
  int min_units = 1, max_units = 1;
  std::vector<VehicleGroup> groups;
  int reference_vehicle = -1;  // index into TrainCatalogue::vehicles(), or -1
  ReferenceBogie reference_bogie = ReferenceBogie::kNone;  // as the vehicle is listed
  double max_speed = 0;        // m/s
};

// A train type as a catalogue row gives it: vehicles by id.
struct TrainTypeRow {
  std::string id;
  std::string category;
  int min_units = 1, max_units = 1;
  struct Group {
    std::vector<std::string> vehicles;
    int min_count = 1, max_count = 1;
  };
  std::vector<Group> groups;
  std::string reference_vehicle;  // empty: none
  std::string reference_bogie;    // "front", "rear" or empty
  double max_speed = 0;           // m/s
};

// Limits that keep a catalogue's work bounded whatever its rows hold.
inline constexpr int kMaxCatalogueVehicles = 1000;
inline constexpr int kMaxCatalogueTrains = 200;
inline constexpr int kMaxVehicleAxles = 64;
inline constexpr int kMaxGroupVehicles = 50;
inline constexpr int kMaxGroupsPerUnit = 20;
inline constexpr int kMaxUnits = 8;
inline constexpr int kMaxGroupCount = 200;
// The recogniser reads a type as axle slots: both orientations of every vehicle of every group,
// once per count for groups of at most kMaxCountedGroup vehicles (train_recognition.hpp). A type
// of more than kMaxTrainSlots slots is refused, so that its reading's work and memory stay
// bounded (kMaxTrainSlots × kMaxReadAxles entries at most).
inline constexpr int kMaxCountedGroup = 12;
inline constexpr int kMaxTrainSlots = 8192;

class TrainCatalogue;

// Whether two vehicle types have the same length and axles within `within` (m), `b` as listed or,
// with mirrored, turned round (b's axles measured from its rear). same_axles(v, v, true): v is
// symmetric.
inline constexpr double kSameAxles = 0.01;  // m
// Axles closer than this to another vehicle's cannot be told from them by their pulses (the
// recogniser's distance tolerance, train_recognition.hpp: kGapToleranceFixed).
inline constexpr double kIndistinguishableAxles = 0.15;  // m
bool same_axles(const VehicleType& a, const VehicleType& b, bool mirrored, double within = kSameAxles);

// Whether a type's unit reads the same either way round (its groups mirror each other and every
// vehicle in them is symmetric within kIndistinguishableAxles, as a Regina unit of two alike cars
// or an X60 whose ends differ by 2 cm): the axles then cannot tell which way a unit runs, and its
// reference bogie's 'front' and 'rear' are taken as it runs.
bool unit_is_palindrome(const TrainType& type, const TrainCatalogue& catalogue);

class TrainCatalogue {
 public:
  // Each checks the row and says what is wrong with it, naming the row's id.
  Status add_vehicle(VehicleType vehicle);
  Status add_train(const TrainTypeRow& row);

  const std::vector<VehicleType>& vehicles() const { return vehicles_; }
  const std::vector<TrainType>& trains() const { return trains_; }
  int vehicle_index(std::string_view id) const;  // -1 when unknown
  int train_index(std::string_view id) const;    // -1 when unknown

 private:
  std::vector<VehicleType> vehicles_;
  std::vector<TrainType> trains_;
};

}  // namespace railcm
