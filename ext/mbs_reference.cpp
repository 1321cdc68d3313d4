// mbs_reference(crossing_id [, options_json]): the crossing's reference set (the paper's
// sections 5 and 7): every wheel profile at the crossing's dominant speed, with the nominal
// track parameters and, when the crossing has a chosen calibration, the calibrated ones.
// One row per (wheel, parameter set) in mbs_runs; a run whose input hash and code version are
// unchanged is skipped. The runs are computed on all cores; each finished run is written in
// its own transaction from the calling thread, so a kill or an interrupt loses nothing
// finished. SQLITE_DIRECTONLY.
#include <chrono>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "core/calib/params_text.hpp"
#include "core/calib/window_summary.hpp"
#include "core/format.hpp"
#include "core/geo/wheel_set.hpp"
#include "core/io/json_object.hpp"
#include "core/io/json_text.hpp"
#include "core/sim/sim_summary.hpp"
#include "core/sim/simulator.hpp"
#include "ext/functions.hpp"
#include "ext/geo_store.hpp"
#include "ext/mbs_jobs.hpp"
#include "ext/simulation_runs.hpp"
#include "ext/sql_exec.hpp"

namespace railcm::ext {
namespace {

constexpr double kMaxReferenceWheels = 1000;  // the `wheels` option's ceiling

struct ReferenceOptions {
  std::string parameter_set = "both";  // 'nominal', 'calibrated' or 'both'
  std::string wheel;                   // one wheel only
  long long wheels = 0;                // the first N wheels only (0: all)
  long long threads = 0;
  bool force = false;
  std::string excitation = "auto";     // 'auto', 'geometry' or 'parametric'
  std::vector<JsonMember> sim_overrides;
};


bool truthy(const JsonMember& m, const Call& call) {
  if (const auto* b = std::get_if<bool>(&m.value)) return *b;
  if (const auto* d = std::get_if<double>(&m.value)) return *d != 0;
  call.fail("options_json: \"" + m.key + "\" must be true or false");
}

std::string text_of(const JsonMember& m, const Call& call) {
  if (const auto* t = std::get_if<std::string>(&m.value)) return *t;
  call.fail("options_json: \"" + m.key + "\" must be a string");
}

// A whole number from 0 to `ceiling` (docs/functions.md, mbs_reference's options).
long long count_of(const JsonMember& m, const Call& call, double ceiling) {
  const auto* d = std::get_if<double>(&m.value);
  if (!d || *d < 0 || *d != std::floor(*d) || *d > ceiling) {
    call.fail("options_json: \"" + m.key + "\" must be a whole number from 0 to " + fmt_num(ceiling) + ", found " +
              (d ? fmt_num(*d) : std::string("a non-number")));
  }
  return static_cast<long long>(*d);
}

ReferenceOptions parse_options(const Call& call, std::string_view text) {
  ReferenceOptions o;
  std::vector<JsonMember> members;
  const Status s = parse_flat_json_object(text.empty() ? std::string_view("{}") : text, members);
  if (!s.ok()) call.fail("options_json: " + s.message());
  for (const JsonMember& m : members) {
    if (m.key == "parameter_set") {
      o.parameter_set = text_of(m, call);
      if (o.parameter_set != "nominal" && o.parameter_set != "calibrated" && o.parameter_set != "both") {
        call.fail("options_json: \"parameter_set\" must be 'nominal', 'calibrated' or 'both', found '" +
                  o.parameter_set + "'");
      }
    } else if (m.key == "wheel") {
      o.wheel = text_of(m, call);
    } else if (m.key == "wheels") {
      o.wheels = count_of(m, call, kMaxReferenceWheels);
    } else if (m.key == "threads") {
      o.threads = count_of(m, call, kMaxThreads);
    } else if (m.key == "force") {
      o.force = truthy(m, call);
    } else if (m.key == "excitation") {
      o.excitation = text_of(m, call);
      if (o.excitation != "auto" && o.excitation != "geometry" && o.excitation != "parametric") {
        call.fail("options_json: \"excitation\" must be 'auto', 'geometry' or 'parametric', found '" + o.excitation + "'");
      }
    } else {
      o.sim_overrides.push_back(m);  // a simulator parameter, checked by set_param
    }
  }
  return o;
}

void apply_overrides(const Call& call, const std::vector<JsonMember>& overrides, sim::SimParams& p) {
  for (const JsonMember& m : overrides) {
    if (const Status s = calib::apply_param(m, p); !s.ok()) call.fail("options_json: " + s.message());
  }
}

std::string column_text(sqlite3_stmt* s, int i) {
  const unsigned char* t = sqlite3_column_text(s, i);
  return t ? reinterpret_cast<const char*>(t) : "";
}

}  // namespace

// The crossing's nominal parameters: its design's rail fastening (the simulator's fastening
// class and the design row's pads), dominant speed, direction and sensor position. A crossing
// without a design gets the simulator's defaults (a direct fastening).
sim::SimParams crossing_nominal_params(const Call& call, sqlite3* db, const std::string& crossing_id) {
  Statement q(call, db,
              "SELECT c.design, c.direction, c.sensor_offset, c.line_speed, d.fastening, d.pad_stiffness, d.pad_damping "
              "FROM crossings AS c LEFT JOIN designs AS d ON d.design_id = c.design WHERE c.crossing_id = ?1");
  sqlite3_bind_text(q.get(), 1, crossing_id.c_str(), -1, SQLITE_TRANSIENT);
  if (!q.step()) call.fail("no crossing '" + crossing_id + "' in crossings");
  sim::SimParams p;
  sqlite3_stmt* s = q.get();
  if (sqlite3_column_type(s, 0) != SQLITE_NULL) {
    if (sqlite3_column_type(s, 4) == SQLITE_NULL) {
      call.fail("crossing '" + crossing_id + "' names design '" + column_text(s, 0) + "', which designs lacks");
    }
    // The simulator's two fastening classes are those of the paper's two designs.
    p.design = column_text(s, 4) == "resilient" ? "EV-60E" : "UIC60";
    p.pad_stiffness = sqlite3_column_double(s, 5);
    p.pad_damping = sqlite3_column_double(s, 6);
  }
  if (sqlite3_column_type(s, 1) != SQLITE_NULL) p.move = column_text(s, 1);
  if (sqlite3_column_type(s, 2) != SQLITE_NULL) p.sensor_position = sqlite3_column_double(s, 2);
  if (sqlite3_column_type(s, 3) == SQLITE_NULL) {
    call.fail("crossing '" + crossing_id + "' has no line_speed (its dominant speed, m/s)");
  }
  p.speed = sqlite3_column_double(s, 3);
  return p;
}

namespace {

bool table_exists(const Call& call, sqlite3* db, const char* name) {
  Statement q(call, db, "SELECT 1 FROM sqlite_master WHERE type IN ('table', 'view') AND name = ?1");
  sqlite3_bind_text(q.get(), 1, name, -1, SQLITE_STATIC);
  return q.step();
}

}  // namespace

// The wheel set: the database's wheel_profiles when present, else the 19 profiles of core/geo.
std::vector<std::string> reference_wheel_ids(const Call& call, sqlite3* db) {
  std::vector<std::string> ids;
  if (table_exists(call, db, "wheel_profiles")) {
    Statement q(call, db, "SELECT wheel_id FROM wheel_profiles ORDER BY rowid");
    while (q.step()) ids.push_back(column_text(q.get(), 0));
  }
  if (ids.empty()) {
    std::vector<geo::NamedWheelProfile> set;
    call.check(geo::make_wheel_set(1e-3, set));
    for (const auto& w : set) ids.push_back(w.id);
  }
  return ids;
}

namespace {

struct Calibration {
  long long id = 0;
  std::string params_json;
};

Calibration chosen_calibration(const Call& call, sqlite3* db, const std::string& crossing_id) {
  Calibration c;
  Statement q(call, db, "SELECT calibration_id, params_json FROM calibrations WHERE crossing_id = ?1 AND chosen = 1");
  sqlite3_bind_text(q.get(), 1, crossing_id.c_str(), -1, SQLITE_TRANSIENT);
  if (q.step()) c.id = sqlite3_column_int64(q.get(), 0), c.params_json = column_text(q.get(), 1);
  return c;
}

}  // namespace

bool crossing_has_geometry(const Call& call, sqlite3* db, const std::string& crossing_id) {
  long long scan_date = 0;
  return table_exists(call, db, "crossing_scans") && latest_scan_date(db, crossing_id, scan_date).ok();
}

std::string run_reference(const Call& call, sqlite3* db, const std::string& crossing_id, std::string_view options_text,
                          long long request_id) {
  const auto start = std::chrono::steady_clock::now();
  const ReferenceOptions o = parse_options(call, options_text);
  sim::SimParams nominal = crossing_nominal_params(call, db, crossing_id);
  nominal.distance = calib::kReferenceDistance;
  nominal.time_step = calib::kReferenceTimeStep;
  apply_overrides(call, o.sim_overrides, nominal);
  if (const Status v = nominal.validate(); !v.ok()) call.fail("crossing '" + crossing_id + "': " + v.message());

  const Calibration calibration = chosen_calibration(call, db, crossing_id);
  std::vector<std::pair<std::string, sim::SimParams>> sets;
  if (o.parameter_set != "calibrated") sets.emplace_back("nominal", nominal);
  if (o.parameter_set != "nominal" && calibration.id > 0) {
    sim::SimParams p = nominal;
    const Status s = calib::apply_params_json(calibration.params_json, p);
    if (!s.ok()) call.fail("calibration " + std::to_string(calibration.id) + ": " + s.message());
    apply_overrides(call, o.sim_overrides, p);  // resolution options apply to both sets
    if (const Status v = p.validate(); !v.ok()) call.fail("calibration " + std::to_string(calibration.id) + ": " + v.message());
    sets.emplace_back("calibrated", p);
  }
  if (o.parameter_set == "calibrated" && calibration.id == 0) {
    call.fail("crossing '" + crossing_id + "' has no chosen calibration (run mbs_calibrate first)");
  }

  std::vector<std::string> wheels = reference_wheel_ids(call, db);
  if (!o.wheel.empty()) {
    bool found = false;
    for (const auto& w : wheels) found = found || w == o.wheel;
    if (!found) call.fail("options_json: no wheel '" + o.wheel + "' in the wheel set");
    wheels = {o.wheel};
  } else if (o.wheels > 0 && static_cast<size_t>(o.wheels) < wheels.size()) {
    wheels.resize(static_cast<size_t>(o.wheels));
  }

  // Every run's inputs, then which of them are already stored with the same hash and code.
  const std::string code = reference_code_version();
  std::vector<SimulationRun> runs;
  const bool geometry = crossing_has_geometry(call, db, crossing_id);
  for (const auto& [set_name, params] : sets) {
    for (const std::string& wheel : wheels) {
      SimulationRun run;
      run.wheel_id = wheel;
      run.label = set_name;
      run.params = params;
      prepare_run(call, db, crossing_id, o.excitation, geometry, run);
      runs.push_back(std::move(run));
    }
  }
  std::vector<size_t> todo;
  {
    Statement stored(call, db,
                     "SELECT 1 FROM mbs_runs WHERE crossing_id = ?1 AND wheel_id = ?2 AND parameter_set = ?3 "
                     "AND input_hash = ?4 AND code_version = ?5");
    for (size_t k = 0; k < runs.size(); ++k) {
      if (!o.force) {
        stored.reset();
        sqlite3_bind_text(stored.get(), 1, crossing_id.c_str(), -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(stored.get(), 2, runs[k].wheel_id.c_str(), -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(stored.get(), 3, runs[k].label.c_str(), -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(stored.get(), 4, runs[k].hash.c_str(), -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(stored.get(), 5, code.c_str(), -1, SQLITE_TRANSIENT);
        if (stored.step()) continue;
      }
      todo.push_back(k);
    }
  }
  const long long total = static_cast<long long>(runs.size());
  long long done = total - static_cast<long long>(todo.size());
  if (request_id > 0) {
    Transaction txn(call, db);
    report_progress(call, db, request_id, done, total);
    txn.commit();
  }

  Statement write(call, db,
                  "INSERT OR REPLACE INTO mbs_runs (crossing_id, wheel_id, parameter_set, calibration_id, speed, direction, "
                  "q_max, peak_u, peak_v, peak_a, c_u, c_v, c_a, dip_angle, transition, excitation, run_seconds, steps, "
                  "dofs, unconverged_steps, code_version, input_hash, params_json, computed_at) VALUES (?1, ?2, ?3, ?4, "
                  "?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21, ?22, ?23, ?24)");
  auto write_run = [&](const SimulationRun& run) {
    sqlite3_stmt* w = write.get();
    write.reset();
    sqlite3_bind_text(w, 1, crossing_id.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(w, 2, run.wheel_id.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(w, 3, run.label.c_str(), -1, SQLITE_TRANSIENT);
    if (run.label == "calibrated") sqlite3_bind_int64(w, 4, calibration.id);
    sqlite3_bind_double(w, 5, run.params.speed);
    sqlite3_bind_text(w, 6, run.params.move.c_str(), -1, SQLITE_TRANSIENT);
    const sim::SimSummary& s = run.summary;
    const double values[] = {s.q_max, s.peak_u, s.peak_v, s.peak_a, s.c_u, s.c_v, s.c_a, run.dip_angle, run.transition};
    for (int k = 0; k < 9; ++k) bind_or_null(w, 7 + k, values[k]);
    sqlite3_bind_text(w, 16, run.excitation_kind.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_double(w, 17, run.seconds);
    sqlite3_bind_int(w, 18, s.steps);
    sqlite3_bind_int(w, 19, s.dofs);
    sqlite3_bind_int(w, 20, run.unconverged_steps);
    sqlite3_bind_text(w, 21, code.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(w, 22, run.hash.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(w, 23, run.params_json.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_double(w, 24, unix_now());
    write.step();
    report_progress(call, db, request_id, ++done, total);
  };
  auto describe_run = [](const SimulationRun& r) { return r.wheel_id + " (" + r.label + ")"; };
  const long long computed =
      simulate_runs(call, db, runs, todo, worker_count(o.threads, todo.size()), write_run, describe_run);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return "{\"crossing_id\":" + json_quoted(crossing_id) + ",\"runs\":" + std::to_string(total) + ",\"computed\":" +
         std::to_string(computed) + ",\"skipped\":" + std::to_string(total - static_cast<long long>(todo.size())) +
         ",\"calibration_id\":" + (calibration.id > 0 ? std::to_string(calibration.id) : std::string("null")) +
         ",\"seconds\":" + fmt_num(seconds) + "}";
}

namespace {

void mbs_reference(Call& call) {
  sqlite3* db = sqlite3_context_db_handle(call.context());
  require_autocommit(call, db);
  const std::string crossing(call.text(0, "crossing_id"));
  const std::string options = call.has(1) ? std::string(call.text(1, "options_json")) : std::string("{}");
  call.result_text(run_reference(call, db, crossing, options, 0));
}

}  // namespace

const std::vector<ScalarFunction>& reference_functions() {
  static const std::vector<ScalarFunction> table = {
      {"mbs_reference", guarded<mbs_reference>, 1, 2, kDirectOnly},
  };
  return table;
}

}  // namespace railcm::ext
