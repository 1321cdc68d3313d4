#include "ext/simulation_runs.hpp"

#include "core/calib/params_text.hpp"
#include "core/calib/parallel_for_each.hpp"
#include "core/calib/window_summary.hpp"
#include "core/stop_token.hpp"
#include "ext/geo_store.hpp"
#include "ext/mbs_jobs.hpp"
#include "ext/sql_exec.hpp"

namespace railcm::ext {

void prepare_run(const Call& call, sqlite3* db, const std::string& crossing_id, const std::string& excitation,
                 bool has_geometry, SimulationRun& run) {
  if (excitation == "geometry" || (excitation == "auto" && has_geometry)) {
    double dip = NAN, transition = NAN;
    const Status s = crossing_excitation(db, crossing_id, run.wheel_id, run.params.move, run.params, run.excitation,
                                         &dip, &transition);
    if (!s.ok()) call.fail("excitation of wheel '" + run.wheel_id + "' at '" + crossing_id + "': " + s.message());
    run.excitation_kind = "geometry";
    run.dip_angle = dip;
    run.transition = transition;
    run.params.dip_position = transition;  // where the voids centre by default (the transition)
  } else {
    call.check(sim::make_dip_excitation(run.params, run.excitation));
    run.excitation_kind = "parametric";
    run.dip_angle = run.params.dip_angle;
    run.transition = run.params.dip_position;
  }
  run.params_json = calib::params_json(run.params, true);
  run.hash = calib::run_input_hash(run.params, run.excitation, run.wheel_id);
}

long long simulate_runs(const Call& call, sqlite3* db, std::vector<SimulationRun>& runs, const std::vector<size_t>& todo,
                        unsigned threads, const std::function<void(const SimulationRun&)>& write,
                        const std::function<std::string(const SimulationRun&)>& describe) {
  long long computed = 0, failed = 0;
  std::string first_error;
  // An interrupt seen by the poll (on this thread, every 50 ms at most) sets the token, which
  // ends the running simulations within a time step; a run stopped so is not written.
  StopToken stop;
  auto work = [&](size_t i) {
    SimulationRun& run = runs[todo[i]];
    const Status s = calib::status_catching([&] {
      sim::SimResult result;
      Status simulated = sim::simulate(run.params, run.excitation, result, &stop);
      if (simulated.ok()) simulated = calib::window_summary(run.params, result, calib::kWindowHalfLength, run.summary);
      run.unconverged_steps = result.unconverged_steps;
      run.seconds = result.seconds;
      return simulated;
    });
    if (!s.ok()) run.error = s.message();
  };
  auto finished = [&](size_t i) {
    const SimulationRun& run = runs[todo[i]];
    if (stop.stop_requested()) return;  // an unfinished run (its error is "interrupted")
    if (!run.error.empty()) {
      ++failed;
      if (first_error.empty()) first_error = describe(run) + ": " + run.error;
      return;
    }
    Transaction txn(call, db);
    write(run);
    ++computed;
    txn.commit();
  };
  bool complete = false;
  try {
    // A failed write (an interrupt surfacing there, say) stops the running simulations too:
    // parallel_for_each joins them before the error propagates.
    auto finished_or_stop = [&](size_t i) {
      try {
        finished(i);
      } catch (...) {
        stop.request_stop();
        throw;
      }
    };
    complete = calib::parallel_for_each(todo.size(), threads, work, finished_or_stop, interrupt_poll(db, stop));
  } catch (const SqlError&) {
    if (!interrupted(db)) throw;  // an interrupt may also surface as a failed write
  }
  if (!complete || stop.stop_requested()) {
    call.fail("interrupted after " + std::to_string(computed) + " of " + std::to_string(todo.size()) +
                  " runs to compute; those are committed, and the next call resumes",
              SQLITE_INTERRUPT);
  }
  if (failed > 0) {
    call.fail(std::to_string(failed) + " of " + std::to_string(todo.size()) + " runs failed (the " +
              std::to_string(computed) + " others are committed); first: " + first_error);
  }
  return computed;
}

void bind_or_null(sqlite3_stmt* s, int i, double v) {
  if (std::isfinite(v)) {
    sqlite3_bind_double(s, i, v);
  } else {
    sqlite3_bind_null(s, i);
  }
}

}  // namespace railcm::ext
