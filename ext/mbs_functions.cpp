// mbs_*: the reference simulator (core/sim, docs/simulator.md) from SQL. Parameters are a flat
// JSON object of SI values (keys in docs/functions.md); every function is SQLITE_DIRECTONLY:
// deterministic but expensive, so that a schema object in a database from elsewhere cannot
// start one. A run over the size or time limits stops with an error.
#include <cmath>
#include <complex>
#include <numbers>
#include <string>

#include "core/calib/params_text.hpp"
#include "core/format.hpp"
#include "core/io/json_object.hpp"
#include "core/sim/sim_params.hpp"
#include "core/sim/sim_summary.hpp"
#include "core/sim/simulator.hpp"
#include "core/sim/track_frf.hpp"
#include "ext/functions.hpp"
#include "ext/geo_store.hpp"
#include "ext/mbs_jobs.hpp"

namespace railcm::ext {
namespace {

// The stored-geometry excitation (issue 5): 'crossing_id' and 'wheel_id' (with 'direction',
// an alias of 'move') in place of the parametric dip.
struct RunInput {
  sim::SimParams params;
  std::string crossing_id, wheel_id;
  bool stored_geometry() const { return !crossing_id.empty(); }
};

RunInput params_arg(const Call& call, int i) {
  std::vector<JsonMember> members;
  const Status parsed = parse_flat_json_object(call.text(i, "params_json"), members);
  if (!parsed.ok()) call.fail_arg(i, "params_json", parsed.message());
  RunInput in;
  sim::SimParams& params = in.params;
  std::string move_key, direction;
  bool dip_keys = false;
  for (const JsonMember& m : members) {
    const auto* text = std::get_if<std::string>(&m.value);
    if (m.key == "crossing_id" || m.key == "wheel_id" || m.key == "direction") {
      if (!text || text->empty()) call.fail_arg(i, "params_json", "key \"" + m.key + "\" must be a non-empty string");
      if (m.key == "crossing_id") in.crossing_id = *text;
      else if (m.key == "wheel_id") in.wheel_id = *text;
      else direction = *text;
      continue;
    }
    if (m.key == "move" && text) move_key = *text;
    if (m.key.rfind("dip_", 0) == 0) dip_keys = true;
    if (const Status s = calib::apply_param(m, params); !s.ok()) call.fail_arg(i, "params_json", s.message());
  }
  if (!direction.empty()) {
    const Status d = check_direction(direction);
    if (!d.ok()) call.fail_arg(i, "params_json", "key \"direction\": " + d.message());
    if (!move_key.empty() && move_key != direction)
      call.fail_arg(i, "params_json", "\"direction\" = '" + direction + "' contradicts \"move\" = '" + move_key + "'");
    const Status s = sim::set_param(params, "move", std::string_view(direction));
    if (!s.ok()) call.fail_arg(i, "params_json", s.message());
  }
  if (in.crossing_id.empty() != in.wheel_id.empty())
    call.fail_arg(i, "params_json", "\"crossing_id\" and \"wheel_id\" go together; found only \"" +
                                        std::string(in.crossing_id.empty() ? "wheel_id" : "crossing_id") + "\"");
  if (in.stored_geometry() && dip_keys)
    call.fail_arg(i, "params_json", "the parametric dip keys (dip_*) cannot be combined with \"crossing_id\": the "
                                    "excitation is the stored geometry's wheel trajectory");
  const Status valid = params.validate();
  if (!valid.ok()) call.fail_arg(i, "params_json", valid.message());
  return in;
}

// Runs the simulation; with stored geometry also returns the kinematics' dip angle and transition.
// The simulation runs on a pool thread while this one watches for sqlite3_interrupt.
void run(sqlite3* db, const Call& call, RunInput& in, sim::SimResult& result, double& dip_angle, double& transition) {
  dip_angle = transition = std::nan("");
  if (!in.stored_geometry()) {
    call.check(run_interruptible(db, [&](const StopToken* stop) { return sim::simulate(in.params, result, stop); }));
    return;
  }
  sim::SimExcitation excitation;
  call.check(crossing_excitation(db, in.crossing_id, in.wheel_id, in.params.move, in.params, excitation, &dip_angle,
                                 &transition));
  // The void centre (when not set) and the summaries' reference follow the transition.
  in.params.dip_position = transition;
  call.check(in.params.validate());
  call.check(run_interruptible(db, [&](const StopToken* stop) {
    return sim::simulate(in.params, excitation, result, stop);
  }));
}

void mbs_simulate_rows(Call& call, TableResult& out) {
  sqlite3* db = call.db();
  RunInput in = params_arg(call, 0);
  sim::SimResult result;
  double dip_angle, transition;
  run(db, call, in, result, dip_angle, transition);
  for (Eigen::Index k = 0; k < result.out_t.size(); ++k) {
    out.add_row({result.out_t[k], result.out_x_lead[k], result.out_q1[k], result.out_q2[k], result.out_u[k],
                 result.out_v[k], static_cast<double>(result.out_a[static_cast<size_t>(k)])});
  }
}

void mbs_summary(Call& call) {
  RunInput in = params_arg(call, 0);
  sim::SimResult result;
  double dip_angle, transition;
  run(sqlite3_context_db_handle(call.context()), call, in, result, dip_angle, transition);
  const sim::SimParams& params = in.params;
  sim::SimSummary s;
  call.check(sim::summarize(params, result, s));
  const std::string kinematics = in.stored_geometry() ? ",\"dip_angle\":" + fmt_num(dip_angle) + ",\"transition\":" + fmt_num(transition) : "";
  call.result_text("{\"q_max\":" + fmt_num(s.q_max) + ",\"peak_u\":" + fmt_num(s.peak_u) + ",\"peak_v\":" +
                   fmt_num(s.peak_v) + ",\"peak_a\":" + fmt_num(s.peak_a) + ",\"c_u\":" + fmt_num(s.c_u) +
                   ",\"c_v\":" + fmt_num(s.c_v) + ",\"c_a\":" + fmt_num(s.c_a) + ",\"steps\":" +
                   std::to_string(s.steps) + ",\"dofs\":" + std::to_string(s.dofs) + ",\"seconds\":" +
                   fmt_num(s.seconds) + kinematics + "}");
}

constexpr long long kMaxFrfPoints = 100000;

void mbs_frf_rows(Call& call, TableResult& out) {
  const sim::SimParams params = params_arg(call, 0).params;
  const double f_min = call.positive(1, "f_min", "Hz");
  const double f_max = call.positive(2, "f_max", "Hz");
  if (!(f_max > f_min)) call.fail_arg(2, "f_max", "= " + fmt_num(f_max) + " Hz must be greater than f_min = " + fmt_num(f_min) + " Hz");
  const long long n = call.integer(3, "n");
  if (n < 2 || n > kMaxFrfPoints) call.fail_arg(3, "n", "must be between 2 and " + std::to_string(kMaxFrfPoints) + ", found " + std::to_string(n));
  sim::FrfResponse response = sim::FrfResponse::kSleeperAccelerance;
  if (call.has(4)) {
    const std::string name(call.text(4, "response"));
    if (name == "rail") {
      response = sim::FrfResponse::kRailReceptance;
    } else if (name != "sleeper") {
      call.fail_arg(4, "response", "must be 'sleeper' or 'rail', found '" + name + "'");
    }
  }
  const Vec f = Vec::LinSpaced(n, f_min, f_max);
  Eigen::VectorXcd frf;
  call.check(run_interruptible(call.db(), [&](const StopToken* stop) {
    return sim::track_frf(params, response, f, frf, stop);
  }));
  for (Eigen::Index k = 0; k < n; ++k) out.add_row({f[k], std::abs(frf[k]), std::arg(frf[k])});
}

}  // namespace

const std::vector<ScalarFunction>& mbs_scalar_functions() {
  static const std::vector<ScalarFunction> table = {
      {"mbs_summary", guarded<mbs_summary>, 1, 1, kDirectOnly},
  };
  return table;
}

const std::vector<TableFunction>& mbs_table_functions() {
  static const std::vector<TableFunction> table = {
      {"mbs_frf", "f REAL, magnitude REAL, phase REAL", {"params_json", "f_min", "f_max", "n", "response"}, 4,
       mbs_frf_rows, kDirectOnly},
  };
  return table;
}

// mbs_simulate reads the database when the params name a stored crossing and wheel.
const std::vector<TableFunction>& mbs_db_table_functions() {
  static const std::vector<TableFunction> table = {
      {"mbs_simulate", "t REAL, x REAL, q1 REAL, q2 REAL, u REAL, v REAL, a REAL", {"params_json"}, 1,
       mbs_simulate_rows, kDirectOnly},
  };
  return table;
}

}  // namespace railcm::ext
