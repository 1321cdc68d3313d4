// A batch of reference-like simulations (one wheel over one crossing each) that mbs_reference
// and mbs_figure16 share: each run's inputs and outcome, its excitation from the crossing's
// stored scan or the parametric dip, and the batch computed on the worker threads with every
// finished run written in its own transaction from the connection's thread (a kill or an
// interrupt loses nothing finished).
#pragma once

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "core/sim/sim_params.hpp"
#include "core/sim/sim_summary.hpp"
#include "core/sim/simulator.hpp"
#include "ext/sql_function.hpp"

namespace railcm::ext {

struct SimulationRun {
  std::string wheel_id;
  std::string label;  // what else tells the run apart: its parameter set, or its pad design
  sim::SimParams params;
  sim::SimExcitation excitation;
  std::string excitation_kind;  // 'geometry' or 'parametric'
  double dip_angle = NAN, transition = NAN;
  std::string hash, params_json;
  // Outcome (written by the worker).
  sim::SimSummary summary;
  int unconverged_steps = 0;
  double seconds = 0;
  std::string error;
};

// The wheel's excitation: its trajectory over the crossing's latest stored scan ('geometry';
// `excitation` 'geometry', or 'auto' when the crossing has one) or the parametric dip of the
// params ('parametric'). Also sets params_json and hash from the final params.
void prepare_run(const Call& call, sqlite3* db, const std::string& crossing_id, const std::string& excitation,
                 bool has_geometry, SimulationRun& run);

// Simulates runs[todo[i]] for every i on `threads` threads; `write` stores one finished run
// (called on this thread, inside a transaction this function opens and commits). Fails with
// SQLITE_INTERRUPT after an interrupt (the finished runs are committed), or naming the first
// failed run. Returns the number of runs written.
long long simulate_runs(const Call& call, sqlite3* db, std::vector<SimulationRun>& runs, const std::vector<size_t>& todo,
                        unsigned threads, const std::function<void(const SimulationRun&)>& write,
                        const std::function<std::string(const SimulationRun&)>& describe);

// Binds v, or NULL when it is not finite.
void bind_or_null(sqlite3_stmt* s, int i, double v);

}  // namespace railcm::ext
