// railcm-read: one channel of a logger's HDF5 or WAV file, for scripts/railcm-ingest, which runs
// it as a separate process with a time limit (libhdf5 may crash or loop on a damaged file; the
// SQLite extension never parses one). docs/readers.md describes the options and the output.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>

#include "core/format.hpp"
#include "core/io/bounded_file.hpp"
#include "core/io/json_text.hpp"
#include "readers/hdf5_recording.hpp"
#include "readers/wav_recording.hpp"

namespace {

using railcm::Status;
using railcm::readers::ChannelSamples;
using railcm::readers::ReadRequest;

constexpr const char* kUsage =
    "usage: railcm-read [--format hdf5|wav] [--dataset PATH] [--channel N] [--scale X] [--offset X]\n"
    "                   [--rate-attribute NAME] FILE\n";

int usage(const std::string& message) {
  std::fprintf(stderr, "railcm-read: %s\n%s", message.c_str(), kUsage);
  return 2;
}

bool parse_finite(const char* text, double& value) {
  errno = 0;
  char* end = nullptr;
  value = std::strtod(text, &end);
  return *text != '\0' && end && *end == '\0' && errno == 0 && std::isfinite(value);
}

// Names in a damaged file need not be UTF-8: bytes outside ASCII are escaped, so the line is
// always valid JSON.
std::string json_string(const std::string& s) { return railcm::json_quoted(s, railcm::NonAscii::kEscape); }

std::string exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

bool write_all(const void* data, size_t n) { return std::fwrite(data, 1, n, stdout) == n; }

int run(int argc, char** argv) {
  std::string format, file;
  double scale = 1.0, offset = 0.0;
  ReadRequest request;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (arg.rfind("--", 0) != 0) {
      if (!file.empty()) return usage("one FILE only (found '" + file + "' and '" + arg + "')");
      file = arg;
      continue;
    }
    if (i + 1 >= argc) return usage(arg + " needs a value");
    const char* value = argv[++i];
    if (arg == "--format") {
      format = value;
      if (format != "hdf5" && format != "wav") return usage("--format = '" + format + "' is not hdf5 or wav");
    } else if (arg == "--dataset") {
      request.dataset = value;
      if (request.dataset.empty()) return usage("--dataset is empty");
    } else if (arg == "--rate-attribute") {
      request.rate_attribute = value;
      if (request.rate_attribute.empty()) return usage("--rate-attribute is empty");
    } else if (arg == "--channel") {
      char* end = nullptr;
      errno = 0;
      const long long channel = std::strtoll(value, &end, 10);
      if (*value == '\0' || *end != '\0' || errno != 0 || channel < 1 ||
          channel > railcm::readers::kMaxChannels) {
        return usage("--channel = " + railcm::quoted_excerpt(value) + " is not a channel number from 1 to " +
                     std::to_string(railcm::readers::kMaxChannels));
      }
      request.channel = channel;
    } else if (arg == "--scale" || arg == "--offset") {
      double& target = arg == "--scale" ? scale : offset;
      if (!parse_finite(value, target))
        return usage(arg + " = " + railcm::quoted_excerpt(value) + " is not a finite number");
    } else {
      return usage("unknown option " + railcm::quoted_excerpt(arg));
    }
  }
  if (file.empty()) return usage("FILE is missing");
  if (format.empty()) {
    const size_t dot = file.rfind('.');
    std::string ext = dot == std::string::npos ? "" : file.substr(dot);
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (ext == ".h5" || ext == ".hdf5" || ext == ".he5") format = "hdf5";
    if (ext == ".wav") format = "wav";
    if (format.empty())
      return usage("'" + file + "': --format is needed (the name ends neither in .h5, .hdf5 nor .wav)");
  }
  if (format == "wav" && !request.dataset.empty()) return usage("--dataset applies to hdf5 files only");
  if (format == "wav" && !request.rate_attribute.empty())
    return usage("--rate-attribute applies to hdf5 files only");

  const auto fail = [&](const std::string& message) {
    std::fprintf(stderr, "railcm-read: '%s' %s\n", file.c_str(), message.c_str());
    return 1;
  };
  std::string data;
  if (Status st = railcm::read_bounded_file(file, railcm::readers::kMaxFileBytes, data); !st.ok()) {
    std::fprintf(stderr, "railcm-read: %s\n", st.message().c_str());
    return 1;
  }
  if (data.empty()) return fail("is empty");
  ChannelSamples samples;
  const Status st = format == "hdf5" ? railcm::readers::read_hdf5(data, request, samples)
                                     : railcm::readers::read_wav(data, request, samples);
  if (!st.ok()) return fail(st.message());
  data = std::string();  // the bytes are no longer needed
  if (samples.has_fs && !(samples.fs >= railcm::kMinSampleRate && samples.fs <= railcm::kMaxSampleRate)) {
    return fail("states a sampling rate of " + railcm::fmt_num(samples.fs) + " Hz (" + samples.fs_from +
                "), outside [" + railcm::fmt_num(railcm::kMinSampleRate) + ", " +
                railcm::fmt_num(railcm::kMaxSampleRate) + "] Hz");
  }
  // In this order, as the manifest's columns say; a neutral scale or offset is not applied, so
  // that a stored -0.0 stays -0.0.
  for (size_t i = 0; i < samples.values.size(); ++i) {
    double& v = samples.values[i];
    const double stored = v;
    if (scale != 1.0) v *= scale;
    if (offset != 0.0) v += offset;
    if (!std::isfinite(v)) {
      return fail("sample " + std::to_string(i + 1) + " of channel " + std::to_string(request.channel) +
                  " is " + railcm::fmt_num(stored) +
                  (std::isfinite(stored) ? ", not finite after scale and offset" : ": not finite"));
    }
  }
  std::string header =
      "{\"format\": " + json_string(format) + ", \"type\": " + json_string(samples.type) +
      ", \"channels\": " + std::to_string(samples.channels) +
      ", \"channel\": " + std::to_string(request.channel) +
      ", \"samples\": " + std::to_string(samples.values.size()) +
      ", \"fs\": " + (samples.has_fs ? exact(samples.fs) : std::string("null")) +
      ", \"fs_from\": " + (samples.has_fs ? json_string(samples.fs_from) : std::string("null")) + "}\n";
  bool ok = write_all(header.data(), header.size());
  // Little-endian float64, whatever this machine's byte order.
  constexpr size_t kBlock = 8192;
  unsigned char buf[kBlock * 8];
  for (size_t i = 0; ok && i < samples.values.size(); i += kBlock) {
    const size_t n = std::min(kBlock, samples.values.size() - i);
    for (size_t k = 0; k < n; ++k) {
      uint64_t bits;
      std::memcpy(&bits, &samples.values[i + k], 8);
      for (int b = 0; b < 8; ++b)
        buf[k * 8 + static_cast<size_t>(b)] = static_cast<unsigned char>(bits >> (8 * b));
    }
    ok = write_all(buf, n * 8);
  }
  if (!ok || std::fflush(stdout) != 0) {
    std::fprintf(stderr, "railcm-read: cannot write the samples: %s\n", std::strerror(errno));
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::bad_alloc&) {
    std::fputs("railcm-read: out of memory\n", stderr);
    return 1;
  }
}
