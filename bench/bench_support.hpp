// What the benchmarks share: failing loudly, running SQL, timing, the machine's load, and the
// exactly-8-s X2 recordings they synthesize. Header only: bench/*.cpp are one executable each.
#pragma once

#include <sqlite3.h>

#include <cerrno>  // program_invocation_short_name (glibc)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "fixtures/synth/passage_synth.hpp"
#include "fixtures/synth/train_layout.hpp"

namespace railcm::bench {

[[noreturn]] inline void die(const std::string& message) {
  std::fprintf(stderr, "%s: %s\n", program_invocation_short_name, message.c_str());
  std::exit(1);
}

inline void exec(sqlite3* db, const std::string& sql) {
  char* error = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error) != SQLITE_OK) {
    const std::string message = error ? error : "unknown error";
    sqlite3_free(error);
    die("SQL failed: " + message + "\n  in: " + sql.substr(0, 400));
  }
}

inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The 1, 5 and 15 minute load averages, as /proc/loadavg has them.
inline std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

// Sets spec's lead-in and lead-out so that the recording of its train (first to last axle at
// spec.speed) lasts exactly record_seconds.
inline void fit_record(synth::PassageSpec& spec, double record_seconds, double lead_in) {
  synth::TrainLayout layout;
  if (auto s = synth::make_train_layout(spec.train, spec.n_coaches, spec.power_car_leading, layout); !s.ok()) {
    die(s.message());
  }
  const double span = (layout.axles.back().offset - layout.axles.front().offset) / spec.speed;
  spec.lead_in = lead_in;
  spec.lead_out = (record_seconds - 0.5 / spec.fs) - lead_in - span;
}

}  // namespace railcm::bench
