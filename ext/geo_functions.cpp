// geo_*: wheel profiles, crossing geometry and wheel-crossing kinematics from the database
// (sql/migrations/005_geometry.sql, docs/geometry.md, docs/functions.md). Every function reads
// or writes tables, so all are SQLITE_DIRECTONLY: a schema object in a database from elsewhere
// cannot call them.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "core/format.hpp"
#include "core/geo/crossing_geometry.hpp"
#include "core/geo/crossing_profiles.hpp"
#include "core/geo/fatigue_area.hpp"
#include "core/geo/point_cloud.hpp"
#include "core/geo/scan_pipeline.hpp"
#include "core/geo/wheel_set.hpp"
#include "core/io/json_object.hpp"
#include "core/io/bounded_file.hpp"
#include "ext/functions.hpp"
#include "ext/geo_store.hpp"
#include "ext/sql_exec.hpp"

namespace railcm::ext {
namespace {

sqlite3* db_of(const Call& call) { return sqlite3_context_db_handle(call.context()); }

std::string direction_arg(const Call& call, int i) {
  if (!call.has(i)) return "facing";
  const std::string d(call.text(i, "direction"));
  const Status s = check_direction(d);
  if (!s.ok()) call.fail_arg(i, "direction", s.message());
  return d;
}

// Wheel profiles are sampled every 0.1 mm when generated.
constexpr double kWheelSpacing = 1e-4;

void geo_load_wheel_set(Call& call) {
  sqlite3* db = db_of(call);
  std::vector<geo::NamedWheelProfile> set;
  call.check(geo::make_wheel_set(kWheelSpacing, set));
  Savepoint savepoint(call, db, "geo_load_wheel_set");
  for (const auto& w : set) {
    const char* kind = w.kind == geo::WheelKind::kNominal ? "nominal" : w.kind == geo::WheelKind::kWorn ? "worn" : "hollow";
    call.check(store_wheel_profile(db, w.id, kind, w.profile, "railcm wheel set (docs/geometry.md)"));
  }
  savepoint.release();
  call.result_int(static_cast<long long>(set.size()));
}

// A wheel profile is a few hundred points; the file may hold comments beside them.
constexpr size_t kMaxWheelProfileFileBytes = size_t{16} << 20;

// CSV of (y, z) in m, one point a line; an optional header line, '#' comments.
void geo_import_wheel_csv(Call& call) {
  sqlite3* db = db_of(call);
  const std::string wheel_id(call.text(0, "wheel_id"));
  if (wheel_id.empty()) call.fail_arg(0, "wheel_id", "is empty");
  const std::string path(call.text(1, "path"));
  std::string bytes;
  const Status read = read_bounded_file(path, kMaxWheelProfileFileBytes, bytes);
  if (!read.ok()) call.fail_arg(1, "path", read.message(), read.kind() == Status::Kind::kTooLarge ? SQLITE_TOOBIG : SQLITE_ERROR);
  std::istringstream in(bytes);
  std::vector<std::pair<double, double>> points;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    for (char& c : line)
      if (c == ',' || c == ';' || c == '\t' || c == '\r') c = ' ';
    std::istringstream fields(line);
    std::string a, b, extra;
    if (!(fields >> a)) continue;
    if (!(fields >> b) || (fields >> extra))
      call.fail_arg(1, "path", "'" + path + "' line " + std::to_string(number) + ": expected two values y,z");
    char* end_a = nullptr;
    char* end_b = nullptr;
    const double y = std::strtod(a.c_str(), &end_a), z = std::strtod(b.c_str(), &end_b);
    if (*end_a || *end_b || !std::isfinite(y) || !std::isfinite(z)) {
      if (points.empty() && number == 1) continue;  // a header
      call.fail_arg(1, "path", "'" + path + "' line " + std::to_string(number) + ": '" + a + "', '" + b + "' are not numbers");
    }
    if (std::abs(y) > 0.2 || std::abs(z) > 0.1)
      call.fail_arg(1, "path", "'" + path + "' line " + std::to_string(number) + ": y = " + fmt_num(y) + ", z = " + fmt_num(z) +
                                   " is not a wheel profile point in m (mm given?)");
    points.emplace_back(y, z);
  }
  std::sort(points.begin(), points.end());
  geo::WheelProfile profile;
  for (const auto& [y, z] : points) {
    profile.y.push_back(y);
    profile.z.push_back(z);
  }
  const Status valid = profile.validate(("'" + path + "'").c_str());
  if (!valid.ok()) call.fail_arg(1, "path", valid.message());
  Savepoint savepoint(call, db, "geo_import_wheel_csv");
  call.check(store_wheel_profile(db, wheel_id, "measured", profile, path));
  savepoint.release();
  call.result_int(static_cast<long long>(profile.y.size()));
}

// The nominal 1:18.5 design (fixtures/geometry/nominal_crossing.md) as profiles every 10 mm,
// 0.1 mm laterally: the reference a scan is compared against.
void geo_store_nominal_crossing(Call& call) {
  sqlite3* db = db_of(call);
  refuse_inside_writing_statement(call, db);  // before the work, which its savepoint would refuse
  const std::string crossing_id(call.text(0, "crossing_id"));
  const long long scan_date = call.has(1) ? call.integer(1, "scan_date") : 0;
  geo::CrossingProfiles profiles;
  call.check(geo::sample_crossing_profiles(geo::CrossingGeometry(), -1.2, 1.6, 0.01, -0.080, 0.080, 1e-4, profiles));
  ScanFacts facts;
  facts.source = "nominal 1:18.5 design (core/geo CrossingGeometry defaults)";
  facts.coverage = 1.0;
  Savepoint savepoint(call, db, "geo_store_nominal_crossing");
  call.check(store_crossing_profiles(db, crossing_id, scan_date, profiles, facts));
  savepoint.release();
  call.result_int(profiles.stations());
}

void geo_import_scan(Call& call) {
  sqlite3* db = db_of(call);
  refuse_inside_writing_statement(call, db);  // before the work, which its savepoint would refuse
  const std::string crossing_id(call.text(0, "crossing_id"));
  if (crossing_id.empty()) call.fail_arg(0, "crossing_id", "is empty");
  const long long scan_date = call.integer(1, "scan_date");
  const std::string path(call.text(2, "path"));
  geo::CloudFormat format = geo::CloudFormat::kAuto;
  double scale = 1.0;
  geo::ScanOptions options;
  if (call.has(3)) {
    std::vector<JsonMember> members;
    const Status parsed = parse_flat_json_object(call.text(3, "options_json"), members);
    if (!parsed.ok()) call.fail_arg(3, "options_json", parsed.message());
    for (const JsonMember& m : members) {
      const auto* number = std::get_if<double>(&m.value);
      const auto* text = std::get_if<std::string>(&m.value);
      if (m.key == "format" && text) {
        if (*text == "xyz") format = geo::CloudFormat::kXyz;
        else if (*text == "ply") format = geo::CloudFormat::kAuto;
        else call.fail_arg(3, "options_json", "\"format\" must be 'xyz' or 'ply', found '" + *text + "'");
      } else if (m.key == "unit" && text) {
        if (*text == "m") scale = 1.0;
        else if (*text == "mm") scale = 1e-3;
        else call.fail_arg(3, "options_json", "\"unit\" must be 'm' or 'mm', found '" + *text + "'");
      } else if ((m.key == "outlier_radius" || m.key == "max_gap") && number) {
        // Tolerances of a scan in m: a few mm. Beyond 0.1 m the neighbour searches would span
        // the whole scan (mm given as m?).
        if (!(*number > 0 && *number <= 0.1))
          call.fail_arg(3, "options_json", "\"" + m.key + "\" = " + fmt_num(*number) + " m is outside (0, 0.1] m");
        (m.key == "outlier_radius" ? options.outlier_radius : options.max_gap) = *number;
      } else {
        call.fail_arg(3, "options_json", "unknown key or bad value \"" + m.key + "\" (keys: format, unit, outlier_radius, max_gap)");
      }
    }
  }
  geo::PointCloud cloud;
  call.check(geo::read_point_cloud(path, format, scale, cloud));
  geo::ScanResult result;
  {
    const Status s = geo::process_scan(cloud, options, result);
    if (!s.ok()) call.fail("'" + path + "': " + s.message());
  }
  ScanFacts facts;
  facts.source = path;
  facts.points = result.points;
  facts.outliers = result.outliers;
  facts.coverage = result.coverage;
  facts.station_coverage = result.station_coverage;
  facts.note = "{\"crossing_ratio\":" + fmt_num(result.crossing_ratio) + "}";
  Savepoint savepoint(call, db, "geo_import_scan");
  call.check(store_crossing_profiles(db, crossing_id, scan_date, result.profiles, facts));
  savepoint.release();
  call.result_text("{\"points\":" + std::to_string(result.points) + ",\"outliers\":" + std::to_string(result.outliers) +
                   ",\"stations\":" + std::to_string(result.profiles.stations()) + ",\"x_first\":" +
                   fmt_num(result.profiles.x.front()) + ",\"x_last\":" + fmt_num(result.profiles.x.back()) +
                   ",\"coverage\":" + fmt_num(result.coverage) + ",\"crossing_ratio\":" + fmt_num(result.crossing_ratio) +
                   "}");
}

void geo_wheel_z(Call& call) {
  const std::string wheel_id(call.text(0, "wheel_id"));
  const double y = call.real(1, "y");
  geo::WheelProfile profile;
  call.check(load_wheel_profile(db_of(call), wheel_id, profile));
  const double z = profile.z_at(y);
  if (std::isnan(z)) {
    call.result_null();  // off the profile
    return;
  }
  call.result_double(z);
}

void geo_cone_angle(Call& call) {
  const std::string wheel_id(call.text(0, "wheel_id"));
  geo::WheelProfile profile;
  call.check(load_wheel_profile(db_of(call), wheel_id, profile));
  double phi = 0;
  call.check(geo::cone_angle(profile, phi));
  call.result_double(phi);
}

CrossingKinematics kinematics_of(const Call& call) {
  const std::string crossing_id(call.text(0, "crossing_id"));
  const std::string wheel_id(call.text(1, "wheel_id"));
  const std::string direction = direction_arg(call, 2);
  CrossingKinematics k;
  call.check(crossing_kinematics(db_of(call), crossing_id, wheel_id, direction, sim::VehicleParams().wheel_radius, k));
  return k;
}

void geo_transition(Call& call) { call.result_double(kinematics_of(call).transition); }
void geo_dip_angle(Call& call) { call.result_double(kinematics_of(call).dip_angle); }

void geo_trajectory_rows(Call& call, TableResult& out) {
  sqlite3* db = call.db();
  const std::string crossing_id(call.text(0, "crossing_id"));
  const std::string wheel_id(call.text(1, "wheel_id"));
  const std::string direction = direction_arg(call, 2);
  CrossingKinematics k;
  call.check(crossing_kinematics(db, crossing_id, wheel_id, direction, sim::VehicleParams().wheel_radius, k));
  const geo::WheelTrajectory& t = k.trajectory;
  for (size_t i = 0; i < t.x.size(); ++i)
    out.add_row({t.x[i], t.z[i], std::string(t.rail[i] == geo::RailPart::kNose ? "nose" : "wing")});
}

void geo_height_difference(Call& call) {
  const std::string crossing_id(call.text(0, "crossing_id"));
  const double x = call.real(1, "x");
  const double y_nose = call.has(2) ? call.real(2, "y_nose") : geo::kConeRootY;
  const double y_wing = call.has(3) ? call.real(3, "y_wing") : geo::kConeFieldY;
  geo::CrossingProfiles profiles;
  call.check(load_crossing_profiles(db_of(call), crossing_id, kLatestScan, profiles));
  double d = 0;
  call.check(geo::nose_wing_height_difference(profiles, x, y_nose, y_wing, d));
  call.result_double(d);
}

// The fatigue area over every stored wheel: the shortest stretch holding `share` of their
// transitions (default 0.9).
void geo_fatigue_area(Call& call) {
  sqlite3* db = db_of(call);
  const std::string crossing_id(call.text(0, "crossing_id"));
  const std::string direction = direction_arg(call, 1);
  const double share = call.has(2) ? call.real(2, "share") : 0.9;
  if (!(share > 0 && share <= 1)) call.fail_arg(2, "share", "= " + fmt_num(share) + " must be in (0, 1]");
  std::vector<std::string> wheels;
  {
    Statement q(call, db, "SELECT wheel_id FROM wheel_profiles ORDER BY wheel_id");
    while (q.step()) wheels.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 0)));
  }
  if (wheels.empty()) call.fail("no wheel profiles stored (geo_load_wheel_set())");
  std::vector<double> transitions;
  for (const std::string& w : wheels) {
    CrossingKinematics k;
    call.check(crossing_kinematics(db, crossing_id, w, direction, sim::VehicleParams().wheel_radius, k));
    transitions.push_back(k.transition);
  }
  geo::FatigueArea area;
  call.check(geo::fatigue_area(transitions, share, area));
  call.result_text("{\"x_from\":" + fmt_num(area.x_from) + ",\"x_to\":" + fmt_num(area.x_to) + ",\"length\":" +
                   fmt_num(area.length()) + ",\"inside\":" + std::to_string(area.inside) + ",\"wheels\":" +
                   std::to_string(area.total) + "}");
}

}  // namespace

const std::vector<ScalarFunction>& geo_scalar_functions() {
  static const std::vector<ScalarFunction> table = {
      {"geo_load_wheel_set", guarded<geo_load_wheel_set>, 0, 0, kDirectOnly},
      {"geo_import_wheel_csv", guarded<geo_import_wheel_csv>, 2, 2, kDirectOnly},
      {"geo_store_nominal_crossing", guarded<geo_store_nominal_crossing>, 1, 2, kDirectOnly},
      {"geo_import_scan", guarded<geo_import_scan>, 3, 4, kDirectOnly},
      {"geo_wheel_z", guarded<geo_wheel_z>, 2, 2, kDirectOnly},
      {"geo_cone_angle", guarded<geo_cone_angle>, 1, 1, kDirectOnly},
      {"geo_transition", guarded<geo_transition>, 2, 3, kDirectOnly},
      {"geo_dip_angle", guarded<geo_dip_angle>, 2, 3, kDirectOnly},
      {"geo_height_difference", guarded<geo_height_difference>, 2, 4, kDirectOnly},
      {"geo_fatigue_area", guarded<geo_fatigue_area>, 1, 3, kDirectOnly},
  };
  return table;
}

const std::vector<TableFunction>& geo_table_functions() {
  static const std::vector<TableFunction> table = {
      {"geo_trajectory", "x REAL, z REAL, rail TEXT", {"crossing_id", "wheel_id", "direction"}, 2, geo_trajectory_rows,
       kDirectOnly},
  };
  return table;
}

}  // namespace railcm::ext
