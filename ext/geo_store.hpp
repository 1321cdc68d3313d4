// Crossing geometry and wheel profiles in the database (sql/migrations/005_geometry.sql), and
// what is computed from them: the rigid-wheel trajectory, transition and dip angle of a stored
// wheel over a stored crossing, and the simulator excitation it makes.
//
// These helpers return a Status (no SQL error, no exception for bad input), so that any ext/
// code can call them with the connection of an SQL function (sqlite3_context_db_handle).
// Scan date: the crossing's latest scan unless one is given (kLatestScan).
//
// Stable API for the per-crossing reference simulations (do not change the signatures):
//   Status crossing_excitation(sqlite3* db, const std::string& crossing_id,
//                              const std::string& wheel_id, const std::string& direction,
//                              const sim::SimParams& params, sim::SimExcitation& out,
//                              double* dip_angle, double* transition);
// - direction: 'facing' or 'trailing'. The rigid-wheel trajectory z(x) is the same for both
//   (a trailing move meets the transition from the nose side); it is validated and kept so
//   that a later, direction-dependent model keeps this signature. The simulator's own
//   direction is params.move: set it to the same value.
// - out: the crossing-rail wheel of both wheelsets gets the stored wheel's trajectory over the
//   crossing's latest scan (x from the nose tip, z in m, every 2 mm, constant beyond its ends,
//   relative to its height at the end the move comes from, so that the run starts level);
//   the other rail's wheels are smooth. params is read only for checks (params.vehicle's
//   wheel radius is the kinematics' radius).
// - dip_angle (rad, positive for a dip) and transition (m from the nose tip): optional outputs
//   (nullptr: not wanted), the same numbers geo_dip_angle() and geo_transition() give.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

#include "core/geo/crossing_profiles.hpp"
#include "core/geo/wheel_kinematics.hpp"
#include "core/geo/wheel_profile.hpp"
#include "core/sim/sim_params.hpp"
#include "core/sim/wheel_trajectory.hpp"
#include "core/status.hpp"
#include "ext/sql_function.hpp"

namespace railcm::ext {

inline constexpr long long kLatestScan = std::numeric_limits<long long>::min();

// Kinematics defaults for stored geometry (docs/geometry.md).
inline constexpr double kTrajectoryStep = 0.002;     // m
inline constexpr double kDipHalfWindow = 0.15;       // m, the paper's +-15 cm
inline constexpr double kHoleBridge = 0.15;          // m, scan holes bridged along x for the wheel

// A stored wheel profile; error naming the wheel if it is not there.
Status load_wheel_profile(sqlite3* db, const std::string& wheel_id, geo::WheelProfile& out);

// Replaces (or adds) a wheel profile with its points; the caller owns the transaction.
// kind: 'nominal', 'worn', 'hollow' or 'measured'.
Status store_wheel_profile(sqlite3* db, const std::string& wheel_id, const std::string& kind,
                           const geo::WheelProfile& profile, const std::string& source);

// The scan date of a crossing's latest scan; error if the crossing has none.
Status latest_scan_date(sqlite3* db, const std::string& crossing_id, long long& scan_date);

// A stored scan's profiles (scan_date = kLatestScan: the latest).
Status load_crossing_profiles(sqlite3* db, const std::string& crossing_id, long long scan_date,
                              geo::CrossingProfiles& out);

// Facts stored beside a scan's profiles.
struct ScanFacts {
  std::string source;
  long long points = 0;
  long long outliers = 0;
  double coverage = std::numeric_limits<double>::quiet_NaN();  // 0..1
  std::vector<double> station_coverage;                        // per station, or empty
  std::string note;                                            // JSON text or empty
};

// Stores a scan and all its profiles, replacing a scan of the same crossing and date. Call it
// within a Savepoint (ext/sql_exec.hpp), which makes it all or nothing, as store_wheel_profile.
Status store_crossing_profiles(sqlite3* db, const std::string& crossing_id, long long scan_date,
                               const geo::CrossingProfiles& profiles, const ScanFacts& facts);

// 'facing' or 'trailing', else an error naming the value.
Status check_direction(const std::string& direction);

// The stored wheel's rigid trajectory over the crossing's latest scan (wheelset centred,
// radius `wheel_radius`), its transition (m from the nose tip) and dip angle (rad).
struct CrossingKinematics {
  geo::WheelTrajectory trajectory;
  double transition = std::numeric_limits<double>::quiet_NaN();
  double dip_angle = std::numeric_limits<double>::quiet_NaN();
};
Status crossing_kinematics(sqlite3* db, const std::string& crossing_id, const std::string& wheel_id,
                           const std::string& direction, double wheel_radius, CrossingKinematics& out);

Status crossing_excitation(sqlite3* db, const std::string& crossing_id, const std::string& wheel_id,
                           const std::string& direction, const sim::SimParams& params, sim::SimExcitation& out,
                           double* dip_angle, double* transition);

}  // namespace railcm::ext
