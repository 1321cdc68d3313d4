#include "ext/sql_function.hpp"

#include <algorithm>
#include <cmath>
#include <bit>
#include <cstring>
#include <limits>

#include "core/format.hpp"
#include "core/io/recording_codec.hpp"
#include "core/io/utf8.hpp"
#include "core/recording_limits.hpp"

namespace railcm::ext {
namespace {

const char* type_name(int type) {
  switch (type) {
    case SQLITE_INTEGER: return "INTEGER";
    case SQLITE_FLOAT: return "REAL";
    case SQLITE_TEXT: return "TEXT";
    case SQLITE_BLOB: return "BLOB";
    default: return "NULL";
  }
}

}  // namespace

std::string decode_float32(const void* data, size_t bytes, Vec& out) {
  if (is_coded_recording(data, bytes)) {
    std::vector<float> samples;
    const Status s = decode_recording(data, bytes, static_cast<size_t>(kMaxRecordingSamples), samples);
    if (!s.ok()) return s.message();
    out.resize(static_cast<Eigen::Index>(samples.size()));
    for (size_t i = 0; i < samples.size(); ++i) out[static_cast<Eigen::Index>(i)] = samples[i];
    return {};
  }
  if (bytes % 4 != 0) {
    return "invalid float32 BLOB length: must be divisible by 4, found " + std::to_string(bytes);
  }
  const size_t n = bytes / 4;
  if (n > static_cast<size_t>(std::numeric_limits<Eigen::Index>::max())) return "BLOB too large";
  out.resize(static_cast<Eigen::Index>(n));
  if constexpr (std::endian::native == std::endian::little) {
    // Chunks copied out (the BLOB may be unaligned), checked and widened in one loop the
    // compiler vectorises, rather than in a pass for each. A chunk with a non-finite sample (all
    // exponent bits set) sends the whole BLOB the slow way below, for its message.
    constexpr size_t kChunk = 1024;
    uint32_t chunk[kChunk];
    double* widened = out.data();
    bool finite = true;
    for (size_t i0 = 0; i0 < n && finite; i0 += kChunk) {
      const size_t m = std::min(kChunk, n - i0);
      std::memcpy(chunk, static_cast<const unsigned char*>(data) + 4 * i0, 4 * m);
      uint32_t non_finite = 0;
      for (size_t i = 0; i < m; ++i) {
        non_finite |= static_cast<uint32_t>((chunk[i] & 0x7f800000u) == 0x7f800000u);
        widened[i0 + i] = static_cast<double>(std::bit_cast<float>(chunk[i]));
      }
      finite = non_finite == 0;
    }
    if (finite) return {};
  }
  const auto* bytes_in = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) {
    // Little-endian by definition of the format, whatever the host.
    const unsigned char* p = bytes_in + 4 * i;
    uint32_t bits = uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
    float sample;
    std::memcpy(&sample, &bits, 4);
    if (!std::isfinite(sample)) {
      return "sample " + std::to_string(i) + " is not finite (" + fmt_num(sample) + ")";
    }
    out[static_cast<Eigen::Index>(i)] = sample;
  }
  return {};
}

std::string encode_float32(const Vec& samples, std::vector<unsigned char>& bytes) {
  bytes.resize(static_cast<size_t>(samples.size()) * 4);
  for (Eigen::Index i = 0; i < samples.size(); ++i) {
    // Values up to half a float32 step above FLT_MAX round to FLT_MAX (as ts_to_json's text of
    // FLT_MAX does when read back); beyond that they do not fit.
    constexpr double kFloatMax = std::numeric_limits<float>::max();
    constexpr double kRoundsToMax = 3.4028235677973366e+38;  // (2 - 2^-24) 2^127
    double value = samples[i];
    if (!std::isfinite(value) || std::fabs(value) >= kRoundsToMax) {
      return "result sample " + std::to_string(i) + " = " + fmt_num(value) + " does not fit a float32";
    }
    value = std::clamp(value, -kFloatMax, kFloatMax);
    const float sample = static_cast<float>(value);
    uint32_t bits;
    std::memcpy(&bits, &sample, 4);
    unsigned char* p = bytes.data() + 4 * i;
    p[0] = bits & 0xff;
    p[1] = (bits >> 8) & 0xff;
    p[2] = (bits >> 16) & 0xff;
    p[3] = (bits >> 24) & 0xff;
  }
  return {};
}

std::string message_text(std::string_view bytes) {
  std::string out;
  out.reserve(bytes.size());
  for (size_t i = 0; i < bytes.size();) {
    const size_t n = utf8_sequence_length(bytes, i);
    if (n == 0) {
      static const char kHex[] = "0123456789abcdef";
      const unsigned char c = static_cast<unsigned char>(bytes[i]);
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xF];
      ++i;
      continue;
    }
    out.append(bytes.substr(i, n));
    i += n;
  }
  return out;
}

void result_error(sqlite3_context* ctx, const std::string& message, int code) {
  // A failed std::string for the message itself leaves SQLite's own "out of memory".
  if (code == SQLITE_NOMEM && message.empty()) return sqlite3_result_error_nomem(ctx);
  sqlite3_result_error(ctx, message.c_str(), static_cast<int>(message.size()));
  if (code != SQLITE_ERROR) sqlite3_result_error_code(ctx, code);
}

void Call::fail(const std::string& message, int code) const {
  throw SqlError(message_text(std::string(function()) + ": " + message), code);
}

void Call::fail_arg(int i, const char* name, const std::string& detail, int code) const {
  fail("argument " + std::to_string(i + 1) + " (" + name + ") " + detail, code);
}

void Call::check(const Status& status) const {
  switch (status.kind()) {
    case Status::Kind::kOk: return;
    case Status::Kind::kTooLarge: fail(status.message(), SQLITE_TOOBIG);
    case Status::Kind::kOutOfMemory: fail(status.message(), SQLITE_NOMEM);
    case Status::Kind::kInterrupted: fail(status.message(), SQLITE_INTERRUPT);
    case Status::Kind::kInvalid: break;
  }
  fail(status.message());
}

Vec Call::signal(int i, const char* name) const {
  const int type = sqlite3_value_type(argv_[i]);
  if (type != SQLITE_BLOB) {
    fail_arg(i, name, std::string("must be a BLOB of float32 samples, found ") + type_name(type));
  }
  const auto bytes = static_cast<size_t>(sqlite3_value_bytes(argv_[i]));
  const void* data = sqlite3_value_blob(argv_[i]);
  // A coded recording says how many samples it holds (core/io/recording_codec.hpp).
  const size_t samples = is_coded_recording(data, bytes) ? coded_recording_samples(data, bytes) : bytes / 4;
  if (samples > static_cast<size_t>(kMaxRecordingSamples)) {
    fail_arg(i, name, over_recording_limit(static_cast<long long>(samples)), SQLITE_TOOBIG);
  }
  Vec out;
  const std::string error = decode_float32(data, bytes, out);
  if (!error.empty()) fail_arg(i, name, error);
  return out;
}

double Call::real(int i, const char* name) const {
  const int type = sqlite3_value_type(argv_[i]);
  if (type != SQLITE_INTEGER && type != SQLITE_FLOAT) {
    fail_arg(i, name, std::string("must be a number, found ") + type_name(type));
  }
  const double value = sqlite3_value_double(argv_[i]);
  if (!std::isfinite(value)) fail_arg(i, name, "must be finite, found " + fmt_num(value));
  return value;
}

double Call::positive(int i, const char* name, const char* unit) const {
  const double value = real(i, name);
  if (!(value > 0)) fail_arg(i, name, "must be > 0 " + std::string(unit) + ", found " + fmt_num(value));
  return value;
}

long long Call::integer(int i, const char* name) const {
  const int type = sqlite3_value_type(argv_[i]);
  if (type == SQLITE_INTEGER) return sqlite3_value_int64(argv_[i]);
  if (type == SQLITE_FLOAT) {
    const double value = sqlite3_value_double(argv_[i]);
    if (std::isfinite(value) && value == std::floor(value) && std::fabs(value) < 9e15) {
      return static_cast<long long>(value);
    }
    fail_arg(i, name, "must be a whole number, found " + fmt_num(value));
  }
  fail_arg(i, name, std::string("must be an integer, found ") + type_name(type));
}

std::string_view Call::text(int i, const char* name) const {
  const int type = sqlite3_value_type(argv_[i]);
  if (type != SQLITE_TEXT) fail_arg(i, name, std::string("must be TEXT, found ") + type_name(type));
  const auto* data = reinterpret_cast<const char*>(sqlite3_value_text(argv_[i]));
  return {data ? data : "", static_cast<size_t>(sqlite3_value_bytes(argv_[i]))};
}

std::string_view Call::blob(int i, const char* name) const {
  const int type = sqlite3_value_type(argv_[i]);
  if (type != SQLITE_BLOB) fail_arg(i, name, std::string("must be a BLOB, found ") + type_name(type));
  const auto* data = static_cast<const char*>(sqlite3_value_blob(argv_[i]));
  return {data ? data : "", static_cast<size_t>(sqlite3_value_bytes(argv_[i]))};
}

void Call::result_signal(const Vec& samples) const {
  if (samples.size() > kMaxRecordingSamples) {
    fail("result " + over_recording_limit(samples.size()), SQLITE_TOOBIG);
  }
  std::vector<unsigned char> bytes;
  const std::string error = encode_float32(samples, bytes);
  if (!error.empty()) fail(error);
  // An empty signal is an empty BLOB, not NULL.
  sqlite3_result_blob64(ctx_, bytes.empty() ? "" : reinterpret_cast<const char*>(bytes.data()),
                        bytes.size(), SQLITE_TRANSIENT);
}

void Call::result_double(double value) const {
  if (!std::isfinite(value)) fail("result is not finite (" + fmt_num(value) + ")");
  sqlite3_result_double(ctx_, value);
}

void Call::result_int(long long value) const { sqlite3_result_int64(ctx_, value); }

void Call::result_blob(const void* data, size_t bytes) const {
  sqlite3_result_blob64(ctx_, data, bytes, SQLITE_TRANSIENT);
}

void Call::result_text(const std::string& text) const {
  sqlite3_result_text64(ctx_, text.data(), text.size(), SQLITE_TRANSIENT, SQLITE_UTF8);
}

void Call::result_null() const { sqlite3_result_null(ctx_); }

}  // namespace railcm::ext
