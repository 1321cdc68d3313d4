// bench_recording_codec: the recording codec (core/io/recording_codec) beside the previous one
// (bench/recording_codec_previous.hpp) on the recordings of a railcm database, raw or coded as
// they are stored: per passage the float32 bytes and each codec's bytes (the ratio), encode and
// decode times, and the current codec's speed and size relative to the previous one. Every
// recording must come back bit for bit from both (the benchmark dies otherwise).
//   bench_recording_codec DB [--limit N] [--rounds R]
// N: the first N distinct recordings (by source, default 500); R: timing rounds (default 9), each
// encoding and decoding every recording with each codec, the codecs in turn, so that the
// machine's load falls on both alike. Times are the thread's CPU time (another process's turn on
// the core is not counted), of the fastest round. Prints the load average too. Asserts nothing.
#include <sqlite3.h>

#include <algorithm>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bench/bench_support.hpp"
#include "bench/recording_codec_previous.hpp"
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
      // Stored by either codec (the previous one's codec byte is 1).
      if (auto s = railcm::decode_recording(data, bytes, size_t{1} << 22, x); !s.ok()) {
        if (auto t = railcm::bench::previous::decode_recording(data, bytes, size_t{1} << 22, x); !t.ok()) {
          die(s.message());
        }
      }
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

struct Codec {
  const char* name = "";
  std::string (*encode)(const std::vector<float>&) = nullptr;
  railcm::Status (*decode)(const void*, size_t, size_t, std::vector<float>&) = nullptr;
  std::vector<std::string> coded;
  size_t bytes = 0, coded_samples = 0;
  std::vector<double> encode_s, decode_s;  // per round, over all recordings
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
  Codec codecs[2];
  codecs[0].name = "current", codecs[0].encode = railcm::encode_recording, codecs[0].decode = railcm::decode_recording;
  codecs[1].name = "previous", codecs[1].encode = railcm::bench::previous::encode_recording;
  codecs[1].decode = railcm::bench::previous::decode_recording;
  size_t samples = 0;
  for (const auto& x : recordings) samples += x.size();
  for (Codec& c : codecs) {
    for (const auto& x : recordings) {
      c.coded.push_back(c.encode(x));
      c.bytes += c.coded.back().size();
      if (railcm::is_coded_recording(c.coded.back().data(), c.coded.back().size())) c.coded_samples += x.size();
    }
  }
  std::printf("bench_recording_codec: %zu distinct recordings of %s, %.0f samples each on average; load average %s\n",
              recordings.size(), path.c_str(), static_cast<double>(samples) / recordings.size(), load_average().c_str());
  std::vector<float> out;
  for (long r = 0; r < rounds; ++r) {
    for (int turn = 0; turn < 2; ++turn) {
      Codec& c = codecs[(turn + r) % 2];  // each codec first in every other round
      double encode = 0, decode = 0;
      for (size_t i = 0; i < recordings.size(); ++i) {
        double start = thread_seconds();
        const std::string again = c.encode(recordings[i]);
        encode += thread_seconds() - start;
        if (again != c.coded[i]) die(std::string(c.name) + " encoder gave other bytes for recording " + std::to_string(i));
        if (!railcm::is_coded_recording(again.data(), again.size())) continue;
        start = thread_seconds();
        const railcm::Status s = c.decode(again.data(), again.size(), size_t{1} << 22, out);
        decode += thread_seconds() - start;
        if (!s.ok()) die(std::string(c.name) + " decoder: " + s.message());
        if (out.size() != recordings[i].size() || std::memcmp(out.data(), recordings[i].data(), 4 * out.size()) != 0) {
          die(std::string(c.name) + " codec: recording " + std::to_string(i) + " did not come back bit for bit");
        }
      }
      c.encode_s.push_back(encode), c.decode_s.push_back(decode);
    }
  }
  const double n = static_cast<double>(recordings.size()), raw_bytes = 4.0 * static_cast<double>(samples);
  std::printf("float32: %.0f bytes per passage\n", raw_bytes / n);
  for (const Codec& c : codecs) {
    std::printf("%-8s codec: %.0f bytes per passage, %.2f x smaller; encode %.3f ms, decode %.4f ms per passage "
                "(%.2f ns a sample)\n",
                c.name, static_cast<double>(c.bytes) / n, raw_bytes / static_cast<double>(c.bytes),
                1e3 * fastest(c.encode_s) / n, 1e3 * fastest(c.decode_s) / n,
                c.coded_samples ? 1e9 * fastest(c.decode_s) / static_cast<double>(c.coded_samples) : 0.0);
  }
  std::printf("current / previous: decode %.2f x as fast, encode %.2f x as fast, size %.3f x; all %zu recordings bit for "
              "bit (fastest of %ld rounds, thread CPU time)\n",
              fastest(codecs[1].decode_s) / fastest(codecs[0].decode_s),
              fastest(codecs[1].encode_s) / fastest(codecs[0].encode_s),
              static_cast<double>(codecs[0].bytes) / static_cast<double>(codecs[1].bytes), recordings.size(), rounds);
  std::printf("load average after %s\n", load_average().c_str());
  return 0;
}
