// mbs_figure16([options_json]): the paper's Figure 16 cases. Every wheel of the wheel set
// (wheel_profiles, else core/geo's 19) over every crossing of `crossings`, at 160 km/h, with the
// nominal track parameters, the crossing's own direction, sensor position and scanned geometry,
// and each of the two pad designs of the figure: 'UIC60' (stiff, direct fastening: panels a-c)
// and 'EV-60E' (soft, resilient pad: panels d-f), their fastening and pads read from `designs`.
// One row per (crossing, pad design, wheel) in figure16_runs, never in mbs_runs (the reference
// sets); a run whose input hash and code version are unchanged is skipped. v_figure16 gives
// Pearson and the regression error of C_{1-0.2 m,γ} and of the peaks against Q_max per pad
// design. SQLITE_DIRECTONLY.
//
// Options: crossing (one crossing only), wheels (the first N wheels; 0: all), speed (m/s,
// default 160 km/h), threads (0: all cores), force (recompute everything). Returns a JSON summary
// (runs, computed, skipped, seconds).
#include <chrono>
#include <string>
#include <vector>

#include "core/calib/window_summary.hpp"
#include "core/format.hpp"
#include "core/io/options.hpp"
#include "ext/functions.hpp"
#include "ext/mbs_jobs.hpp"
#include "ext/simulation_runs.hpp"
#include "ext/sql_exec.hpp"

namespace railcm::ext {
namespace {

constexpr double kFigure16Speed = 160 / 3.6;  // m/s, the paper's Figures 15 and 16
// The figure's two pad designs: designs.design_id, stiff first.
constexpr const char* kFigure16Designs[] = {"UIC60", "EV-60E"};

std::span<const OptionSpec> figure16_option_specs() {
  static const std::vector<OptionSpec> specs = {
      {"crossing", OptionType::kText, NoValue{}, "one crossing only (default: every crossing)"},
      {"wheels", OptionType::kInteger, 0.0, "the first N wheels of the wheel set only (0: all)", 0, 1000},
      {"speed", OptionType::kNumber, kFigure16Speed, "train speed", 1, 150, "m/s"},
      {"threads", OptionType::kInteger, 0.0, "worker threads (0: all cores)", 0, kMaxThreads},
      {"force", OptionType::kBool, false, "recompute runs whose inputs are unchanged"},
  };
  return specs;
}

std::vector<std::string> figure16_crossings(const Call& call, sqlite3* db, const Options& o) {
  std::vector<std::string> ids;
  Statement q(call, db, "SELECT crossing_id FROM crossings WHERE ?1 IS NULL OR crossing_id = ?1 ORDER BY crossing_id");
  if (o.given("crossing")) sqlite3_bind_text(q.get(), 1, o.text("crossing").c_str(), -1, SQLITE_TRANSIENT);
  while (q.step()) ids.push_back(reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 0)));
  if (ids.empty() && o.given("crossing")) call.fail("options_json: no crossing '" + o.text("crossing") + "' in crossings");
  return ids;
}

// The pad design's fastening class and pads, as crossing_nominal_params reads a crossing's.
void apply_pad_design(const Call& call, sqlite3* db, const char* design_id, sim::SimParams& p) {
  Statement q(call, db, "SELECT fastening, pad_stiffness, pad_damping FROM designs WHERE design_id = ?1");
  sqlite3_bind_text(q.get(), 1, design_id, -1, SQLITE_STATIC);
  if (!q.step() || sqlite3_column_type(q.get(), 0) == SQLITE_NULL) {
    call.fail(std::string("designs lacks the design '") + design_id + "' that Figure 16 uses");
  }
  const unsigned char* fastening = sqlite3_column_text(q.get(), 0);
  p.design = std::string(reinterpret_cast<const char*>(fastening)) == "resilient" ? "EV-60E" : "UIC60";
  p.pad_stiffness = sqlite3_column_double(q.get(), 1);
  p.pad_damping = sqlite3_column_double(q.get(), 2);
}

// The runs, and each one's crossing.
struct Figure16Batch {
  std::vector<SimulationRun> runs;
  std::vector<std::string> crossing;
};

Figure16Batch figure16_batch(const Call& call, sqlite3* db, const Options& o) {
  std::vector<std::string> wheels = reference_wheel_ids(call, db);
  const long long first_wheels = o.integer("wheels");
  if (first_wheels > 0 && static_cast<size_t>(first_wheels) < wheels.size()) wheels.resize(static_cast<size_t>(first_wheels));
  Figure16Batch batch;
  for (const std::string& crossing : figure16_crossings(call, db, o)) {
    const bool geometry = crossing_has_geometry(call, db, crossing);
    for (const char* design : kFigure16Designs) {
      sim::SimParams p = crossing_nominal_params(call, db, crossing);
      apply_pad_design(call, db, design, p);
      p.speed = o.number("speed");
      p.distance = calib::kReferenceDistance;
      p.time_step = calib::kReferenceTimeStep;
      if (const Status v = p.validate(); !v.ok()) call.fail("crossing '" + crossing + "': " + v.message());
      for (const std::string& wheel : wheels) {
        SimulationRun run;
        run.wheel_id = wheel;
        run.label = design;
        run.params = p;
        prepare_run(call, db, crossing, "auto", geometry, run);
        batch.runs.push_back(std::move(run));
        batch.crossing.push_back(crossing);
      }
    }
  }
  return batch;
}

// The runs not stored with the same input hash and code version (all of them when forced).
std::vector<size_t> runs_to_compute(const Call& call, sqlite3* db, const Figure16Batch& batch, const std::string& code,
                                    bool force) {
  std::vector<size_t> todo;
  Statement stored(call, db,
                   "SELECT 1 FROM figure16_runs WHERE crossing_id = ?1 AND pad_design = ?2 AND wheel_id = ?3 "
                   "AND input_hash = ?4 AND code_version = ?5");
  for (size_t k = 0; k < batch.runs.size(); ++k) {
    if (!force) {
      const SimulationRun& run = batch.runs[k];
      stored.reset();
      sqlite3_bind_text(stored.get(), 1, batch.crossing[k].c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_text(stored.get(), 2, run.label.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_text(stored.get(), 3, run.wheel_id.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_text(stored.get(), 4, run.hash.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_text(stored.get(), 5, code.c_str(), -1, SQLITE_TRANSIENT);
      if (stored.step()) continue;
    }
    todo.push_back(k);
  }
  return todo;
}

void mbs_figure16(Call& call) {
  const auto start = std::chrono::steady_clock::now();
  sqlite3* db = sqlite3_context_db_handle(call.context());
  require_autocommit(call, db);
  Options o;
  const Status parsed = parse_options(call.has(0) ? call.text(0, "options_json") : std::string_view("{}"),
                                      figure16_option_specs(), o);
  if (!parsed.ok()) call.fail_arg(0, "options_json", parsed.message());

  Figure16Batch batch = figure16_batch(call, db, o);
  const std::string code = reference_code_version();
  const std::vector<size_t> todo = runs_to_compute(call, db, batch, code, o.boolean("force"));
  const auto crossing_of = [&](const SimulationRun& run) -> const std::string& {
    return batch.crossing[static_cast<size_t>(&run - batch.runs.data())];
  };
  Statement write(call, db,
                  "INSERT OR REPLACE INTO figure16_runs (crossing_id, pad_design, wheel_id, speed, direction, q_max, "
                  "peak_u, peak_v, peak_a, c_u, c_v, c_a, excitation, run_seconds, code_version, input_hash, "
                  "params_json, computed_at) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, "
                  "?16, ?17, ?18)");
  auto write_run = [&](const SimulationRun& run) {
    const std::string& crossing = crossing_of(run);
    sqlite3_stmt* w = write.get();
    write.reset();
    sqlite3_bind_text(w, 1, crossing.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(w, 2, run.label.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(w, 3, run.wheel_id.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_double(w, 4, run.params.speed);
    sqlite3_bind_text(w, 5, run.params.move.c_str(), -1, SQLITE_TRANSIENT);
    const sim::SimSummary& s = run.summary;
    const double values[] = {s.q_max, s.peak_u, s.peak_v, s.peak_a, s.c_u, s.c_v, s.c_a};
    for (int k = 0; k < 7; ++k) bind_or_null(w, 6 + k, values[k]);
    sqlite3_bind_text(w, 13, run.excitation_kind.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_double(w, 14, run.seconds);
    sqlite3_bind_text(w, 15, code.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(w, 16, run.hash.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(w, 17, run.params_json.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_double(w, 18, unix_now());
    write.step();
  };
  auto describe_run = [&](const SimulationRun& r) {
    return r.wheel_id + " at '" + crossing_of(r) + "' (" + r.label + ")";
  };
  const long long computed =
      simulate_runs(call, db, batch.runs, todo, worker_count(o.integer("threads"), todo.size()), write_run, describe_run);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const size_t total = batch.runs.size();
  call.result_text("{\"runs\":" + std::to_string(total) + ",\"computed\":" + std::to_string(computed) +
                   ",\"skipped\":" + std::to_string(total - todo.size()) + ",\"seconds\":" + fmt_num(seconds) +
                   "}");
}

}  // namespace

const std::vector<ScalarFunction>& figure16_functions() {
  static const std::vector<ScalarFunction> table = {
      {"mbs_figure16", guarded<mbs_figure16>, 0, 1, kDirectOnly},
  };
  return table;
}

}  // namespace railcm::ext
