// bench_recording_codec: the recording codec (core/io/recording_codec) on the recordings of a
// railcm database, raw or coded as they are stored: per passage the float32 bytes and the coded
// bytes (their ratio), the encoder's time, and the decoder's time beside the previous decoder's
// (bench/recording_decoder_previous.hpp) on the same coded bytes, with the speed-up; every
// recording must come back bit for bit from both decoders (the benchmark dies otherwise).
//   bench_recording_codec DB [--limit N] [--rounds R]
// N: the first N distinct recordings (by source, default 500); R: timing rounds (default 9),
// each encoding every recording once and decoding it once with each decoder, in turn, so that
// the machine's load falls on all alike. Times are the thread's CPU time (another process's
// turn on the core is not counted), of the fastest round. Prints the load average too.
// Asserts nothing.
#include <sqlite3.h>

#include <algorithm>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bench/bench_support.hpp"
#include "bench/recording_decoder_previous.hpp"
#include "core/io/recording_codec.hpp"

namespace {

using railcm::bench::die;
using railcm::bench::load_average;

// The samples of the first `limit` distinct recordings (one per source), decoded if coded.
std::vector<std::vector<float>> read_recordings(const std::string& path, long limit) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) die("cannot open " + path);
  sqlite3_stmt* q = nullptr;
  const char* sql =
      "SELECT accel FROM passages WHERE passage_id IN (SELECT min(passage_id) FROM passages "
      "WHERE accel IS NOT NULL GROUP BY coalesce(source, passage_id)) ORDER BY passage_id LIMIT ?1";
  if (sqlite3_prepare_v2(db, sql, -1, &q, nullptr) != SQLITE_OK) die(std::string("prepare: ") + sqlite3_errmsg(db));
  sqlite3_bind_int64(q, 1, limit);
  std::vector<std::vector<float>> out;
  while (sqlite3_step(q) == SQLITE_ROW) {
    const void* data = sqlite3_column_blob(q, 0);
    const size_t bytes = static_cast<size_t>(sqlite3_column_bytes(q, 0));
    std::vector<float> x;
    if (railcm::is_coded_recording(data, bytes)) {
      if (auto s = railcm::decode_recording(data, bytes, size_t{1} << 22, x); !s.ok()) die(s.message());
    } else {
      x.resize(bytes / 4);
      if (!x.empty()) std::memcpy(x.data(), data, 4 * x.size());
    }
    out.push_back(std::move(x));
  }
  sqlite3_finalize(q);
  sqlite3_close(db);
  return out;
}

struct Round {
  double encode = 0, current = 0, previous = 0;  // seconds over all recordings
};

double fastest(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

// CPU seconds of this thread: on a shared machine, the time another process takes the core
// is not counted.
double thread_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') die("usage: bench_recording_codec DB [--limit N] [--rounds R]");
  const std::string path = argv[1];
  long limit = 500, rounds = 9;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (i + 1 >= argc) die("missing value after " + arg);
    if (arg == "--limit") limit = std::atol(argv[++i]);
    else if (arg == "--rounds") rounds = std::atol(argv[++i]);
    else die("unknown option " + arg);
  }
  if (limit < 1 || rounds < 1) die("--limit and --rounds must be at least 1");
  const std::vector<std::vector<float>> recordings = read_recordings(path, limit);
  if (recordings.empty()) die(path + " holds no stored recording");
  std::vector<std::string> coded(recordings.size());
  size_t samples = 0, coded_samples = 0, coded_bytes = 0, kept_raw = 0;
  for (size_t i = 0; i < recordings.size(); ++i) {
    coded[i] = railcm::encode_recording(recordings[i]);
    samples += recordings[i].size();
    coded_bytes += coded[i].size();
    if (railcm::is_coded_recording(coded[i].data(), coded[i].size())) {
      coded_samples += recordings[i].size();
    } else {
      ++kept_raw;
    }
  }
  std::printf("bench_recording_codec: %zu distinct recordings of %s, %.0f samples each on average; load average %s\n",
              recordings.size(), path.c_str(), static_cast<double>(samples) / recordings.size(), load_average().c_str());
  std::vector<Round> timed;
  std::vector<float> out;
  for (long r = 0; r < rounds; ++r) {
    Round round;
    for (size_t i = 0; i < recordings.size(); ++i) {
      double start = thread_seconds();
      const std::string again = railcm::encode_recording(recordings[i]);
      round.encode += thread_seconds() - start;
      if (again != coded[i]) die("the encoder gave other bytes for recording " + std::to_string(i));
      if (!railcm::is_coded_recording(coded[i].data(), coded[i].size())) continue;
      for (int which = 0; which < 2; ++which) {
        const bool current = (which + r) % 2 == 0;  // each decoder first in every other round
        start = thread_seconds();
        const railcm::Status s =
            current ? railcm::decode_recording(coded[i].data(), coded[i].size(), size_t{1} << 22, out)
                    : railcm::bench::previous::decode_recording(coded[i].data(), coded[i].size(), size_t{1} << 22, out);
        (current ? round.current : round.previous) += thread_seconds() - start;
        if (!s.ok()) die(std::string(current ? "current" : "previous") + " decoder: " + s.message());
        if (out.size() != recordings[i].size() ||
            std::memcmp(out.data(), recordings[i].data(), 4 * out.size()) != 0) {
          die(std::string(current ? "current" : "previous") + " decoder: recording " + std::to_string(i) +
              " did not come back bit for bit");
        }
      }
    }
    timed.push_back(round);
  }
  const double n = static_cast<double>(recordings.size()), coded_n = n - static_cast<double>(kept_raw);
  std::vector<double> enc, cur, prev;
  for (const Round& r : timed) enc.push_back(r.encode), cur.push_back(r.current), prev.push_back(r.previous);
  const double raw_bytes = 4.0 * static_cast<double>(samples);
  std::printf("bytes per passage: float32 %.0f, stored coded %.0f: %.2f x smaller (%zu of %zu kept raw)\n",
              raw_bytes / n, static_cast<double>(coded_bytes) / n, raw_bytes / static_cast<double>(coded_bytes),
              kept_raw, recordings.size());
  std::printf("encode: %.3f ms per passage (fastest of %ld rounds)\n", 1e3 * fastest(enc) / n, rounds);
  if (coded_n > 0) {
    const double c = 1e3 * fastest(cur) / coded_n, p = 1e3 * fastest(prev) / coded_n;
    std::printf("decode: %.3f ms per passage, previous decoder %.3f ms: %.2f x faster (%.2f ns a sample); "
                "all %.0f bit for bit by both\n",
                c, p, p / c, 1e9 * fastest(cur) / static_cast<double>(coded_samples), coded_n);
  }
  std::printf("load average after %s\n", load_average().c_str());
  return 0;
}
