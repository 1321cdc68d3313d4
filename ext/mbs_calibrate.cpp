// mbs_calibrate(crossing_id [, options_json]): the paper's section 6. The crossing's track
// parameters (ballast stiffness and damping, EV-60E pad stiffness and damping, voided sleepers
// 0..4 and their void depth, crossing-rail bending factor) are fitted to the sleeper
// displacements of the measured passages nearest its dominant speed: the two-step grid search,
// the automated optimiser, or both (core/calib). Each method's result is a calibrations row with
// its whole trace in calibration_trace; the lowest objective becomes the crossing's chosen
// calibration. The simulations run on all cores; progress (simulations done) goes to the
// request row when working for one. SQLITE_DIRECTONLY.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "core/calib/calibration_problem.hpp"
#include "core/calib/params_text.hpp"
#include "core/calib/track_search.hpp"
#include "core/format.hpp"
#include "core/io/json_object.hpp"
#include "ext/functions.hpp"
#include "ext/geo_store.hpp"
#include "ext/mbs_jobs.hpp"
#include "ext/sql_exec.hpp"

namespace railcm::ext {
namespace {

struct CalibrateOptions {
  std::string method = "optimiser";  // 'optimiser', 'grid' or 'both'
  long long passages = 20;           // measured passages nearest the dominant speed (the paper's 20)
  long long threads = 0;
  bool choose = true;                // the best result becomes the crossing's calibration
  calib::OptimiserOptions optimiser;  // keep, screening_iterations, max_iterations
  // Simulated per evaluation: `speeds` quantiles of the passages' speeds x `wheels` profiles
  // at the quantiles of the wheel set's order (S1002, WORN01..15 by cone angle, HOLLOW1..3),
  // or the profiles named in `wheel_ids` (comma-separated).
  long long speeds = 1;
  long long wheels = 5;
  long long screening_speeds = 1;  // the optimiser's screening of the void counts
  long long screening_wheels = 1;
  std::string wheel_ids;
  bool remove_mean = true;  // the signatures' window mean (core/calib/displacement_signature.hpp)
  std::vector<JsonMember> sim_overrides;  // resolution etc.
};

constexpr double kMaxPassages = 1000;  // the `passages` option's ceiling

// ", found V" for an option's refused value (", found a non-number" when it is not a number).
std::string found(const double* number) { return ", found " + (number ? fmt_num(*number) : std::string("a non-number")); }

CalibrateOptions parse_calibrate_options(const Call& call, std::string_view text) {
  CalibrateOptions o;
  std::vector<JsonMember> members;
  const Status s = parse_flat_json_object(text.empty() ? std::string_view("{}") : text, members);
  if (!s.ok()) call.fail("options_json: " + s.message());
  for (const JsonMember& m : members) {
    const auto* number = std::get_if<double>(&m.value);
    const auto* str = std::get_if<std::string>(&m.value);
    const auto* boolean = std::get_if<bool>(&m.value);
    if (m.key == "method") {
      if (!str || (*str != "optimiser" && *str != "grid" && *str != "both" && *str != "evaluate")) {
        call.fail("options_json: \"method\" must be 'optimiser', 'grid', 'both' or 'evaluate'");
      }
      o.method = *str;
    } else if (m.key == "passages" || m.key == "threads") {
      const bool passages = m.key == "passages";
      const double ceiling = passages ? kMaxPassages : kMaxThreads;
      if (!number || *number < (passages ? 1 : 0) || *number != std::floor(*number) || *number > ceiling) {
        call.fail("options_json: \"" + m.key + "\" must be a whole number from " + (passages ? "1" : "0") + " to " +
                  fmt_num(ceiling) + found(number));
      }
      (m.key == "passages" ? o.passages : o.threads) = static_cast<long long>(*number);
    } else if (m.key == "keep" || m.key == "keep_max" || m.key == "screening_iterations" || m.key == "max_iterations") {
      const bool positive = m.key == "keep" || m.key == "keep_max";
      if (!number || *number < (positive ? 1 : 0) || *number != std::floor(*number) || *number > 50) {
        call.fail("options_json: \"" + m.key + "\" must be a whole number from " + (positive ? "1" : "0") + " to 50" +
                  found(number));
      }
      const int value = static_cast<int>(*number);
      (m.key == "keep" ? o.optimiser.keep : m.key == "keep_max" ? o.optimiser.keep_max
                                          : m.key == "max_iterations" ? o.optimiser.max_iterations
                                                                      : o.optimiser.screening_iterations) = value;
    } else if (m.key == "difference_step") {
      if (!number || !(*number > 0) || *number > 0.5) call.fail("options_json: \"difference_step\" must be a number in (0, 0.5]" + found(number));
      o.optimiser.difference_step = *number;
    } else if (m.key == "keep_ratio") {
      if (!number || !(*number >= 1) || *number > 100) call.fail("options_json: \"keep_ratio\" must be a number from 1 to 100" + found(number));
      o.optimiser.keep_ratio = *number;
    } else if (m.key == "speeds" || m.key == "wheels" || m.key == "screening_speeds" || m.key == "screening_wheels") {
      if (!number || *number < 1 || *number != std::floor(*number) || *number > 19) {
        call.fail("options_json: \"" + m.key + "\" must be a whole number from 1 to 19" + found(number));
      }
      (m.key == "speeds" ? o.speeds : m.key == "wheels" ? o.wheels : m.key == "screening_speeds" ? o.screening_speeds
                                                                                              : o.screening_wheels) =
          static_cast<long long>(*number);
    } else if (m.key == "wheel_ids") {
      if (!str || str->empty()) call.fail("options_json: \"wheel_ids\" must be a comma-separated list of wheel ids");
      o.wheel_ids = *str;
    } else if (m.key == "choose" || m.key == "remove_mean" || m.key == "screening_broyden") {
      if (!boolean && !number) call.fail("options_json: \"" + m.key + "\" must be true or false");
      (m.key == "choose" ? o.choose : m.key == "remove_mean" ? o.remove_mean : o.optimiser.screening_broyden) =
          boolean ? *boolean : *number != 0;
    } else {
      o.sim_overrides.push_back(m);
    }
  }
  return o;
}

std::vector<calib::MeasuredPassage> nearest_passages(const Call& call, sqlite3* db, const std::string& crossing_id,
                                                      double line_speed, long long count, std::string& ids) {
  Statement q(call, db,
              "SELECT p.passage_id, p.accel, p.fs, m.speed, m.t0, m.t1 FROM passages AS p "
              "JOIN passage_metrics AS m USING (passage_id) WHERE p.crossing_id = ?1 AND m.speed IS NOT NULL "
              "AND m.t0 IS NOT NULL AND m.t1 IS NOT NULL AND m.saturated = 0 "
              "ORDER BY abs(m.speed - ?2), p.passage_id LIMIT ?3");
  sqlite3_bind_text(q.get(), 1, crossing_id.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_double(q.get(), 2, line_speed);
  sqlite3_bind_int64(q.get(), 3, count);
  std::vector<calib::MeasuredPassage> out;
  while (q.step()) {
    sqlite3_stmt* s = q.get();
    calib::MeasuredPassage p;
    const std::string error =
        decode_float32(sqlite3_column_blob(s, 1), static_cast<size_t>(sqlite3_column_bytes(s, 1)), p.accel);
    if (!error.empty()) call.fail("passage " + std::to_string(sqlite3_column_int64(s, 0)) + ": accel: " + error);
    p.fs = sqlite3_column_double(s, 2);
    p.speed = sqlite3_column_double(s, 3);
    p.t_center = 0.5 * (sqlite3_column_double(s, 4) + sqlite3_column_double(s, 5));
    if (!ids.empty()) ids += ',';
    ids += std::to_string(sqlite3_column_int64(s, 0));
    out.push_back(std::move(p));
  }
  if (out.empty()) {
    call.fail("crossing '" + crossing_id + "' has no measured passage with speed and bogie window "
              "(import passages and run cm_refresh first)");
  }
  return out;
}

// The simulated cases: `speed_count` quantiles of the passages' speeds x wheels over the
// crossing's stored geometry (`wheel_ids`, else `wheel_count` at the quantiles of the wheel
// set's order); without a stored geometry the parametric dip, one case per speed. `text`
// describes them for the evaluation cache's key.
std::vector<calib::SimulationCase> simulation_cases(const Call& call, sqlite3* db, const std::string& crossing_id,
                                                    const sim::SimParams& base,
                                                    const std::vector<calib::MeasuredPassage>& passages, bool geometry,
                                                    long long speed_count, long long wheel_count,
                                                    const std::string& wheel_ids, std::string& text) {
  std::vector<double> passage_speeds, speeds;
  for (const calib::MeasuredPassage& p : passages) passage_speeds.push_back(p.speed);
  call.check(calib::speed_quantiles(passage_speeds, static_cast<int>(speed_count), speeds));
  std::vector<calib::SimulationCase> cases;
  text.clear();
  if (geometry) {
    std::vector<std::string> wheels;
    if (!wheel_ids.empty()) {
      size_t from = 0;
      while (from <= wheel_ids.size()) {
        const size_t comma = std::min(wheel_ids.find(',', from), wheel_ids.size());
        std::string id = wheel_ids.substr(from, comma - from);
        while (!id.empty() && id.front() == ' ') id.erase(id.begin());
        while (!id.empty() && id.back() == ' ') id.pop_back();
        if (!id.empty()) wheels.push_back(id);
        from = comma + 1;
      }
    } else {
      const std::vector<std::string> set = reference_wheel_ids(call, db);
      const size_t n = std::min<size_t>(static_cast<size_t>(wheel_count), set.size());
      for (size_t k = 0; k < n; ++k) {
        wheels.push_back(set[static_cast<size_t>((static_cast<double>(k) + 0.5) * static_cast<double>(set.size()) /
                                                 static_cast<double>(n))]);
      }
    }
    for (const std::string& wheel : wheels) {
      sim::SimExcitation excitation;
      double dip = NAN, transition = NAN;
      const Status s = crossing_excitation(db, crossing_id, wheel, base.move, base, excitation, &dip, &transition);
      if (!s.ok()) call.fail("excitation of wheel '" + wheel + "' at '" + crossing_id + "': " + s.message());
      for (const double v : speeds) {
        calib::SimulationCase c;
        c.label = wheel + " at " + fmt_num(v) + " m/s";
        c.speed = v;
        c.dip_position = transition;
        c.excitation = excitation;
        text += c.label + " " + calib::run_input_hash(base, excitation, wheel) + ";";
        cases.push_back(std::move(c));
      }
    }
  } else {
    sim::SimExcitation excitation;
    call.check(sim::make_dip_excitation(base, excitation));
    for (const double v : speeds) {
      calib::SimulationCase c;
      c.label = "parametric dip at " + fmt_num(v) + " m/s";
      c.speed = v;
      c.dip_position = base.dip_position;
      c.excitation = excitation;
      text += c.label + ";";
      cases.push_back(std::move(c));
    }
  }
  return cases;
}

double estimated_grid_total(const calib::SearchSpace& space, const calib::GridOptions& g) {
  const double pads = space.pads ? static_cast<double>(g.coarse_pad_stiffness.size()) : 1.0;
  const double coarse = (1.0 + space.max_voided_sleepers * static_cast<double>(g.coarse_void_depth.size())) *
                        static_cast<double>(g.coarse_ballast_stiffness.size()) * pads;
  const double steps = 2.0 * g.fine_half_steps + 1;
  const double fine = steps * steps * (space.pads ? steps : 1.0) * static_cast<double>(g.fine_damping_factors.size()) *
                      static_cast<double>(g.fine_bending.size());
  return coarse + fine;
}

void bind_parameters(sqlite3_stmt* s, int first, const calib::TrackParameters& t, const calib::SearchSpace& space) {
  sqlite3_bind_double(s, first, t.ballast_stiffness);
  sqlite3_bind_double(s, first + 1, t.ballast_damping);
  if (space.pads) {
    sqlite3_bind_double(s, first + 2, t.pad_stiffness);
    sqlite3_bind_double(s, first + 3, t.pad_damping);
  } else {
    sqlite3_bind_null(s, first + 2);
    sqlite3_bind_null(s, first + 3);
  }
  sqlite3_bind_int(s, first + 4, t.voided_sleepers);
  sqlite3_bind_double(s, first + 5, t.void_depth);
  sqlite3_bind_double(s, first + 6, t.rail_bending_factor);
}

std::string num(double x) { return std::isfinite(x) ? fmt_num(x) : std::string("null"); }

// The evaluation cache key of a parameter set: every field in round-trip form.
std::string point_key(const calib::TrackParameters& t) {
  char text[256];
  std::snprintf(text, sizeof text, "%.17g %.17g %.17g %.17g %d %.17g %.17g", t.ballast_stiffness, t.ballast_damping,
                t.pad_stiffness, t.pad_damping, t.voided_sleepers, t.void_depth, t.rail_bending_factor);
  return text;
}

// Finished evaluations of one objective (calibration_evaluations): read before simulating a
// batch, written in one transaction as each batch finishes.
class EvaluationCache {
 public:
  EvaluationCache(const Call& call, sqlite3* db, std::string problem_hash)
      : hash_(std::move(problem_hash)),
        find_(call, db, "SELECT objective, residual, error FROM calibration_evaluations "
                        "WHERE problem_hash = ?1 AND point = ?2"),
        store_(call, db, "INSERT OR REPLACE INTO calibration_evaluations (problem_hash, point, objective, residual, "
                         "error, created_at) VALUES (?1, ?2, ?3, ?4, ?5, ?6)") {}

  bool find(const calib::TrackParameters& t, calib::Evaluation& e) {
    const std::string key = point_key(t);
    find_.reset();
    sqlite3_bind_text(find_.get(), 1, hash_.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(find_.get(), 2, key.c_str(), -1, SQLITE_TRANSIENT);
    if (!find_.step()) return false;
    sqlite3_stmt* s = find_.get();
    e = calib::Evaluation();
    if (sqlite3_column_type(s, 0) != SQLITE_NULL) e.objective = sqlite3_column_double(s, 0);
    const int bytes = sqlite3_column_bytes(s, 1);
    e.residual.resize(bytes / static_cast<int>(sizeof(double)));
    if (bytes > 0) std::memcpy(e.residual.data(), sqlite3_column_blob(s, 1), e.residual.size() * sizeof(double));
    if (sqlite3_column_type(s, 2) != SQLITE_NULL) e.error = reinterpret_cast<const char*>(sqlite3_column_text(s, 2));
    find_.reset();
    ++hits_;
    return true;
  }

  // Within the caller's transaction.
  void store(const calib::TrackParameters& t, const calib::Evaluation& e, double now) {
    const std::string key = point_key(t);
    store_.reset();
    sqlite3_stmt* s = store_.get();
    sqlite3_bind_text(s, 1, hash_.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(s, 2, key.c_str(), -1, SQLITE_TRANSIENT);
    if (std::isfinite(e.objective)) sqlite3_bind_double(s, 3, e.objective);
    if (e.residual.size() > 0) {
      sqlite3_bind_blob(s, 4, e.residual.data(), static_cast<int>(e.residual.size() * sizeof(double)), SQLITE_TRANSIENT);
    }
    if (!e.error.empty()) sqlite3_bind_text(s, 5, e.error.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_double(s, 6, now);
    store_.step();
  }

  long long hits() const { return hits_; }

 private:
  std::string hash_;
  Statement find_, store_;
  long long hits_ = 0;
};

}  // namespace

std::string run_calibration(const Call& call, sqlite3* db, const std::string& crossing_id, std::string_view options_text,
                            long long request_id) {
  const auto start_time = std::chrono::steady_clock::now();
  const CalibrateOptions o = parse_calibrate_options(call, options_text);
  sim::SimParams base = crossing_nominal_params(call, db, crossing_id);
  const double line_speed = base.speed;
  base.distance = calib::kCalibrationDistance;
  base.time_step = calib::kCalibrationTimeStep;
  base.element_length = calib::kCalibrationElementLength;
  for (const JsonMember& m : o.sim_overrides) {
    if (const Status s = calib::apply_param(m, base); !s.ok()) call.fail("options_json: " + s.message());
  }
  if (const Status v = base.validate(); !v.ok()) call.fail("crossing '" + crossing_id + "': " + v.message());

  std::string passage_ids;
  const std::vector<calib::MeasuredPassage> passages =
      nearest_passages(call, db, crossing_id, line_speed, o.passages, passage_ids);

  // The simulated cases of the objective and of the optimiser's cheaper screening.
  std::string case_text, screening_text;
  const bool geometry = crossing_has_geometry(call, db, crossing_id);
  const std::string excitation_kind = geometry ? "geometry" : "parametric";
  const std::vector<calib::SimulationCase> cases =
      simulation_cases(call, db, crossing_id, base, passages, geometry, o.speeds, o.wheels, o.wheel_ids, case_text);
  const std::vector<calib::SimulationCase> screening_cases = simulation_cases(
      call, db, crossing_id, base, passages, geometry, o.screening_speeds, o.screening_wheels, "", screening_text);
  const calib::SearchSpace space = calib::search_space_for(base.design);
  calib::CalibrationProblem problem, screening_problem;
  problem.signature.remove_mean = screening_problem.signature.remove_mean = o.remove_mean;
  call.check(calib::make_calibration_problem(base, cases, space, passages, problem));
  call.check(calib::make_calibration_problem(base, screening_cases, space, passages, screening_problem));
  const calib::TrackParameters start = space.start(base);

  const unsigned threads = worker_count(o.threads, 64);
  const calib::GridOptions grid_options;
  const calib::OptimiserOptions optimiser_options = o.optimiser;
  long long done = 0;
  long long total = 1;  // the nominal evaluation
  if (o.method != "optimiser") total += static_cast<long long>(estimated_grid_total(space, grid_options));
  if (o.method != "grid") total += 5 + 35 * optimiser_options.screening_iterations + 7 * std::max(optimiser_options.keep, optimiser_options.keep_max) * optimiser_options.max_iterations;
  bool stopped = false;
  auto progress = [&](long long more) {
    done += more;
    if (request_id > 0) {
      Transaction txn(call, db);
      report_progress(call, db, request_id, done, std::max(done, total));
      txn.commit();
    }
  };
  // Finished evaluations are kept as each batch ends, so that a rerun after a kill or an
  // interrupt replays the deterministic search from them and simulates only what is missing.
  const std::string code_version = reference_code_version();
  auto problem_hash = [&](const std::string& cases_text) {
    return calib::fnv1a_hex(calib::run_input_hash(base, sim::SimExcitation(), "calibration " + passage_ids + " " +
                                                                                  cases_text +
                                                                                  (o.remove_mean ? " mean removed" : "")) +
                            " " + code_version);
  };
  EvaluationCache cache(call, db, problem_hash(case_text));
  EvaluationCache screening_cache(call, db, problem_hash(screening_text));
  auto make_objective = [&](const calib::CalibrationProblem& prob, EvaluationCache& store) -> calib::BatchObjective {
    const int n_sims = static_cast<int>(prob.cases.size());
    return [&, n_sims](const std::vector<calib::TrackParameters>& points, std::vector<calib::Evaluation>& values) {
      if (interrupted(db)) {
        stopped = true;
        return false;
      }
      values.assign(points.size(), calib::Evaluation());
      std::vector<calib::TrackParameters> missing;
      std::vector<size_t> where;
      for (size_t k = 0; k < points.size(); ++k) {
        if (!store.find(points[k], values[k])) missing.push_back(points[k]), where.push_back(k);
        values[k].simulations = n_sims;
      }
      if (!missing.empty()) {
        std::vector<calib::Evaluation> fresh;
        StopToken token;  // set by the poll, on this thread, once db is interrupted
        if (!calib::evaluate_batch(prob, missing, threads, fresh, interrupt_poll(db, token))) {
          stopped = true;  // nothing of the batch is stored: a rerun evaluates it again
          return false;
        }
        Transaction txn(call, db);
        const double now = unix_now();
        for (size_t j = 0; j < missing.size(); ++j) {
          store.store(missing[j], fresh[j], now);
          values[where[j]] = std::move(fresh[j]);
          values[where[j]].simulations = n_sims;
        }
        done += static_cast<long long>(points.size());
        if (request_id > 0) report_progress(call, db, request_id, done, std::max(done, total));
        txn.commit();
      } else {
        progress(static_cast<long long>(points.size()));
      }
      return true;
    };
  };
  const calib::BatchObjective objective = make_objective(problem, cache);
  const calib::BatchObjective screening_objective = make_objective(screening_problem, screening_cache);

  // The nominal parameters' objective, for comparison.
  calib::TrackParameters nominal;
  nominal.ballast_stiffness = base.ballast_stiffness, nominal.ballast_damping = base.ballast_damping;
  nominal.pad_stiffness = base.pad_stiffness_value(), nominal.pad_damping = base.pad_damping_value();
  nominal.voided_sleepers = base.voided_sleepers, nominal.void_depth = base.void_depth;
  nominal.rail_bending_factor = base.rail_bending_factor;
  std::vector<calib::Evaluation> nominal_eval;
  if (!objective({nominal}, nominal_eval)) call.fail("interrupted before the calibration started", SQLITE_INTERRUPT);
  const double nominal_objective = nominal_eval[0].objective;
  if (o.method == "evaluate") {  // the objective at the given parameters only; no calibration stored
    if (!nominal_eval[0].error.empty()) call.fail(nominal_eval[0].error);
    return "{\"crossing_id\":\"" + crossing_id + "\",\"passages\":" + std::to_string(passages.size()) +
           ",\"cases\":" + std::to_string(cases.size()) +
           ",\"objective\":" + num(nominal_objective) + ",\"measured_spread\":" +
           num(std::sqrt(problem.measured_spread)) + "}";
  }

  struct Outcome {
    std::string method;
    calib::SearchResult result;
    double seconds = 0;
    long long id = 0;
  };
  std::vector<Outcome> outcomes;
  for (const char* method : {"grid", "optimiser"}) {
    if (o.method != "both" && o.method != method) continue;
    Outcome out;
    out.method = method;
    const auto t0 = std::chrono::steady_clock::now();
    const Status s = out.method == "grid" ? calib::grid_search(space, start, grid_options, objective, out.result)
                                          : calib::optimise(space, start, optimiser_options, screening_objective,
                                                            objective, out.result);
    call.check(s);
    if (stopped || out.result.stopped) {
      call.fail("interrupted after " + std::to_string(done) + " evaluations; the finished ones are kept in "
                "calibration_evaluations and a rerun resumes from them", SQLITE_INTERRUPT);
    }
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    outcomes.push_back(std::move(out));
  }

  // Store every method's result and trace; the lowest objective becomes the chosen calibration.
  size_t best = 0;
  for (size_t k = 1; k < outcomes.size(); ++k) {
    if (outcomes[k].result.objective < outcomes[best].result.objective) best = k;
  }
  const std::string& code = code_version;
  Transaction txn(call, db);
  if (o.choose) {
    Statement clear(call, db, "UPDATE calibrations SET chosen = 0 WHERE crossing_id = ?1 AND chosen = 1");
    sqlite3_bind_text(clear.get(), 1, crossing_id.c_str(), -1, SQLITE_TRANSIENT);
    clear.step();
  }
  Statement insert(call, db,
                   "INSERT INTO calibrations (crossing_id, method, chosen, ballast_stiffness, ballast_damping, "
                   "pad_stiffness, pad_damping, voided_sleepers, void_depth, rail_bending_factor, params_json, objective, "
                   "nominal_objective, simulations, passages, passage_ids, speed, seconds, options, code_version, "
                   "created_at) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, "
                   "?19, ?20, ?21)");
  Statement trace(call, db,
                  "INSERT INTO calibration_trace (calibration_id, step, phase, ballast_stiffness, ballast_damping, "
                  "pad_stiffness, pad_damping, voided_sleepers, void_depth, rail_bending_factor, objective, note) "
                  "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)");
  const std::string options_copy(options_text);
  for (size_t k = 0; k < outcomes.size(); ++k) {
    Outcome& out = outcomes[k];
    sqlite3_stmt* s = insert.get();
    insert.reset();
    sqlite3_bind_text(s, 1, crossing_id.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(s, 2, out.method.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int(s, 3, o.choose && k == best ? 1 : 0);
    bind_parameters(s, 4, out.result.best, space);
    const std::string params = calib::track_parameters_json(out.result.best, space);
    sqlite3_bind_text(s, 11, params.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_double(s, 12, out.result.objective);
    if (std::isfinite(nominal_objective)) sqlite3_bind_double(s, 13, nominal_objective);
    sqlite3_bind_int(s, 14, out.result.simulations);
    sqlite3_bind_int64(s, 15, static_cast<long long>(passages.size()));
    sqlite3_bind_text(s, 16, passage_ids.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_double(s, 17, base.speed);
    sqlite3_bind_double(s, 18, out.seconds);
    sqlite3_bind_text(s, 19, options_copy.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(s, 20, code.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_double(s, 21, unix_now());
    insert.step();
    out.id = sqlite3_last_insert_rowid(db);
    int step = 0;
    for (const calib::TraceEntry& e : out.result.trace) {
      sqlite3_stmt* t = trace.get();
      trace.reset();
      sqlite3_bind_int64(t, 1, out.id);
      sqlite3_bind_int(t, 2, ++step);
      sqlite3_bind_text(t, 3, e.phase.c_str(), -1, SQLITE_TRANSIENT);
      bind_parameters(t, 4, e.parameters, space);
      if (std::isfinite(e.objective)) sqlite3_bind_double(t, 11, e.objective);
      if (!e.note.empty()) sqlite3_bind_text(t, 12, e.note.c_str(), -1, SQLITE_TRANSIENT);
      trace.step();
    }
  }
  report_progress(call, db, request_id, done, done);
  txn.commit();

  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  std::string json = "{\"crossing_id\":\"" + crossing_id + "\",\"excitation\":\"" + excitation_kind +
                     "\",\"passages\":" + std::to_string(passages.size()) + ",\"nominal_objective\":" +
                     num(nominal_objective) + ",\"measured_spread\":" + num(std::sqrt(problem.measured_spread)) +
                     ",\"cases\":" + std::to_string(cases.size()) + ",\"resumed_evaluations\":" + std::to_string(cache.hits() + screening_cache.hits()) + ",\"chosen\":" + (o.choose ? std::to_string(outcomes[best].id) : std::string("null")) +
                     ",\"calibrations\":[";
  for (size_t k = 0; k < outcomes.size(); ++k) {
    const Outcome& out = outcomes[k];
    json += (k ? ",{" : "{") + std::string("\"calibration_id\":") + std::to_string(out.id) + ",\"method\":\"" +
            out.method + "\",\"objective\":" + num(out.result.objective) + ",\"evaluations\":" +
            std::to_string(out.result.evaluations) + ",\"simulations\":" +
            std::to_string(out.result.simulations) + ",\"seconds\":" + fmt_num(out.seconds) +
            ",\"parameters\":" + calib::track_parameters_json(out.result.best, space) + "}";
  }
  return json + "],\"seconds\":" + fmt_num(seconds) + "}";
}

namespace {

void mbs_calibrate(Call& call) {
  sqlite3* db = sqlite3_context_db_handle(call.context());
  require_autocommit(call, db);
  const std::string crossing(call.text(0, "crossing_id"));
  const std::string options = call.has(1) ? std::string(call.text(1, "options_json")) : std::string("{}");
  call.result_text(run_calibration(call, db, crossing, options, 0));
}

}  // namespace

const std::vector<ScalarFunction>& calibrate_functions() {
  static const std::vector<ScalarFunction> table = {
      {"mbs_calibrate", guarded<mbs_calibrate>, 1, 2, kDirectOnly},
  };
  return table;
}

}  // namespace railcm::ext
