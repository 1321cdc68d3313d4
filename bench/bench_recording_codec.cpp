// bench_recording_codec: the recording codec (core/io/recording_codec) on the recordings of a
// railcm database, raw or coded as they are stored: per passage the float32 bytes and the coded
// bytes (the ratio), encode and decode times. Every recording must come back bit for bit (the
// benchmark dies otherwise).
//   bench_recording_codec DB [--limit N] [--rounds R]
// N: the first N distinct recordings (by source, default 500); R: timing rounds (default 9), each
// encoding and decoding every recording. Times are the thread's CPU time (another process's turn
// on the core is not counted), of the fastest round. Prints the load average too. Asserts nothing.
#include <sqlite3.h>

#include <algorithm>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bench/bench_support.hpp"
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
  size_t samples = 0, coded_bytes = 0, coded_samples = 0;
  std::vector<std::string> coded;
  for (const auto& x : recordings) {
    samples += x.size();
    coded.push_back(railcm::encode_recording(x));
    coded_bytes += coded.back().size();
    if (railcm::is_coded_recording(coded.back().data(), coded.back().size())) coded_samples += x.size();
  }
  std::printf("bench_recording_codec: %zu distinct recordings of %s, %.0f samples each on average; load average %s\n",
              recordings.size(), path.c_str(), static_cast<double>(samples) / recordings.size(), load_average().c_str());
  std::vector<double> encode_s, decode_s;  // per round, over all recordings
  std::vector<float> out;
  for (long r = 0; r < rounds; ++r) {
    double encode = 0, decode = 0;
    for (size_t i = 0; i < recordings.size(); ++i) {
      double start = thread_seconds();
      const std::string again = railcm::encode_recording(recordings[i]);
      encode += thread_seconds() - start;
      if (again != coded[i]) die("the encoder gave other bytes for recording " + std::to_string(i));
      if (!railcm::is_coded_recording(again.data(), again.size())) continue;
      start = thread_seconds();
      const railcm::Status s = railcm::decode_recording(again.data(), again.size(), size_t{1} << 22, out);
      decode += thread_seconds() - start;
      if (!s.ok()) die("decoder: " + s.message());
      if (out.size() != recordings[i].size() || std::memcmp(out.data(), recordings[i].data(), 4 * out.size()) != 0) {
        die("recording " + std::to_string(i) + " did not come back bit for bit");
      }
    }
    encode_s.push_back(encode), decode_s.push_back(decode);
  }
  const double n = static_cast<double>(recordings.size()), raw_bytes = 4.0 * static_cast<double>(samples);
  std::printf("float32: %.0f bytes per passage\n", raw_bytes / n);
  std::printf("coded: %.0f bytes per passage, %.2f x smaller; encode %.3f ms, decode %.4f ms per passage "
              "(%.2f ns a sample); all %zu recordings bit for bit (fastest of %ld rounds, thread CPU time)\n",
              static_cast<double>(coded_bytes) / n, raw_bytes / static_cast<double>(coded_bytes),
              1e3 * fastest(encode_s) / n, 1e3 * fastest(decode_s) / n,
              coded_samples ? 1e9 * fastest(decode_s) / static_cast<double>(coded_samples) : 0.0, recordings.size(),
              rounds);
  std::printf("load average after %s\n", load_average().c_str());
  return 0;
}
