// The long-running mbs_* procedures (mbs_reference, mbs_calibrate) as functions that the SQL
// entry points and the request queue (mbs_process_requests) share: they run on all cores, write
// each finished piece in its own transaction (a kill loses nothing finished), report progress
// into mbs_requests when working for a request, and stop on sqlite3_interrupt.
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "core/calib/parallel_for_each.hpp"
#include "core/sim/sim_params.hpp"
#include "core/status.hpp"
#include "core/stop_token.hpp"
#include "core/worker_count.hpp"
#include "ext/sql_function.hpp"

namespace railcm::ext {

// Version of the reference and calibration procedures; part of mbs_runs.code_version, so
// that a change of method recomputes stored runs.
inline constexpr int kReferenceMethodVersion = 1;
std::string reference_code_version();

// mbs_reference's work; returns its JSON summary. request_id > 0: progress goes to that
// mbs_requests row (done/total), in the transaction of each finished run.
std::string run_reference(const Call& call, sqlite3* db, const std::string& crossing_id, std::string_view options,
                          long long request_id);
// mbs_calibrate's work (ext/mbs_calibrate.cpp); same conventions.
std::string run_calibration(const Call& call, sqlite3* db, const std::string& crossing_id, std::string_view options,
                            long long request_id);

// The crossing's nominal simulator parameters: defaults, then its design, direction (move),
// sensor_offset (sensor_position) and line_speed (speed). Fails naming a missing crossing.
sim::SimParams crossing_nominal_params(const Call& call, sqlite3* db, const std::string& crossing_id);
// The wheel set in its order: the database's wheel_profiles when present, else core/geo's 19.
std::vector<std::string> reference_wheel_ids(const Call& call, sqlite3* db);
// True when the crossing has a stored scan (crossing_excitation can be used).
bool crossing_has_geometry(const Call& call, sqlite3* db, const std::string& crossing_id);

// UPDATE mbs_requests SET done, total, updated_at (no transaction of its own; no-op for id <= 0).
void report_progress(const Call& call, sqlite3* db, long long request_id, long long done, long long total);

// parallel_for_each: core/calib/parallel_for_each.hpp. Its stop poll runs on the calling (the
// connection's) thread every 50 ms at most while the pool works: interrupt_poll(db, token) is
// that poll, true once sqlite3_interrupt was called on db, and then it also sets `token`,
// which the running simulations poll at every time step (they end with "interrupted").
std::function<bool()> interrupt_poll(sqlite3* db, StopToken& token);

// Runs f (a simulation or FRF sweep given the token) on one pool thread while this thread
// watches db for sqlite3_interrupt; returns f's Status, or "interrupted" once interrupted.
// f must not use db.
Status run_interruptible(sqlite3* db, const std::function<Status(const StopToken*)>& f);

// The ceiling of the `threads` option of mbs_reference, mbs_figure16 and mbs_calibrate.
inline constexpr double kMaxThreads = static_cast<double>(kMaxWorkerThreads);

double unix_now();

}  // namespace railcm::ext
