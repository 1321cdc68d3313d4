// The recording codec as it was before the current one (core/io/recording_codec.cpp): codec 1,
// whose blocks interleave each Rice code's unary quotient and low bits, decoded a word at a time
// with a bounds check at every read. bench_recording_codec codes and decodes the same recordings
// with it and with the current codec, side by side. Header only: bench/*.cpp are one executable
// each.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "core/status.hpp"

namespace railcm::bench::previous {

inline constexpr uint32_t kRecordingCodecMagic = 0x7FC05243u;
inline constexpr uint8_t kCodecQuantized = 1;
inline constexpr size_t kCodecHeaderBytes = 17;
inline constexpr size_t kCodecBlock = 32;
inline constexpr int kParameterBits = 6;
inline constexpr int kMaxRiceParameter = 40;
inline constexpr int kRiceEscape = 16;
inline constexpr int kEscapeLengthBits = 7;
// |k| above this is not coded (a sample at 2^40 quanta is beyond any converter).
inline constexpr int64_t kMaxQuantaMagnitude = int64_t{1} << 40;

namespace detail {


inline uint64_t zigzag(int64_t v) { return (static_cast<uint64_t>(v) << 1) ^ static_cast<uint64_t>(v >> 63); }
inline int64_t unzigzag(uint64_t z) { return static_cast<int64_t>(z >> 1) ^ -static_cast<int64_t>(z & 1); }

inline uint32_t float_bits(float x) { return std::bit_cast<uint32_t>(x); }

// The float32 a sample of k quanta decodes to.
inline float sample_of(int64_t k, double q) { return static_cast<float>(static_cast<double>(k) * q); }

class BitWriter {
 public:
  explicit BitWriter(std::string& out) : out_(out) {}
  void bit(bool b) {
    if (used_ == 0) out_.push_back('\0');
    if (b) out_.back() = static_cast<char>(static_cast<unsigned char>(out_.back()) | (1u << used_));
    used_ = (used_ + 1) % 8;
  }
  void bits(uint64_t v, int count) {
    for (int i = 0; i < count; ++i) bit(((v >> i) & 1u) != 0);
  }

 private:
  std::string& out_;
  int used_ = 0;
};

// Reads the bit stream a word at a time (the layout is little-endian, as is this host: the codec
// refuses to work on any other).
class BitReader {
 public:
  BitReader(const unsigned char* data, size_t bytes) : data_(data), bytes_(bytes) {}
  bool bit(bool& b) {
    uint64_t v;
    if (!bits(1, v)) return false;
    b = v != 0;
    return true;
  }
  bool bits(int count, uint64_t& v) {  // count <= 64
    if (pos_ + static_cast<size_t>(count) > 8 * bytes_) return false;
    if (count > kWord) {
      uint64_t low = 0, high = 0;
      bits(32, low), bits(count - 32, high);
      v = low | high << 32;
      return true;
    }
    v = count == 0 ? 0 : peek() & (~uint64_t{0} >> (64 - count));
    pos_ += static_cast<size_t>(count);
    return true;
  }
  // Ones up to and with the zero that ends them, or exactly `limit` ones when there are as many.
  bool unary(uint64_t limit, uint64_t& ones) {
    ones = 0;
    for (;;) {
      const size_t left = 8 * bytes_ - pos_;
      if (left == 0) return false;
      const int valid = static_cast<int>(std::min<size_t>(kWord, left));
      const int run = std::min(std::countr_one(peek()), valid);
      if (ones + static_cast<uint64_t>(run) >= limit) {
        pos_ += static_cast<size_t>(limit - ones);
        ones = limit;
        return true;
      }
      ones += static_cast<uint64_t>(run);
      pos_ += static_cast<size_t>(run);
      if (run < valid) {
        ++pos_;  // the zero
        return true;
      }
    }
  }
  bool byte(uint8_t& b) {
    align();
    if (pos_ / 8 >= bytes_) return false;
    b = data_[pos_ / 8];
    pos_ += 8;
    return true;
  }
  bool varint(uint64_t& v) {
    align();
    v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      uint8_t c;
      if (!byte(c)) return false;
      v |= static_cast<uint64_t>(c & 0x7Fu) << shift;
      if ((c & 0x80u) == 0) return true;
    }
    return false;
  }

 private:
  static constexpr int kWord = 56;  // bits a peek() holds whatever the position within its byte
  void align() { pos_ = (pos_ + 7) & ~size_t{7}; }
  // The bits from pos_ on (zeros past the end).
  uint64_t peek() const {
    const size_t at = pos_ / 8;
    uint64_t w = 0;
    std::memcpy(&w, data_ + at, std::min<size_t>(8, bytes_ - at));
    return w >> (pos_ % 8);
  }

  const unsigned char* data_;
  size_t bytes_, pos_ = 0;
};

inline void put_varint(std::string& out, uint64_t v) {
  while (v >= 0x80) out.push_back(static_cast<char>((v & 0x7F) | 0x80)), v >>= 7;
  out.push_back(static_cast<char>(v));
}

// The Rice parameter that codes the block's values in the fewest bits.
inline int best_parameter(const uint64_t* z, size_t n) {
  int best = 0;
  uint64_t best_bits = std::numeric_limits<uint64_t>::max();
  for (int p = 0; p <= kMaxRiceParameter; ++p) {
    uint64_t total = 0;
    for (size_t i = 0; i < n; ++i) {
      const uint64_t quotient = z[i] >> p;
      total += quotient >= static_cast<uint64_t>(kRiceEscape)
                   ? kRiceEscape + kEscapeLengthBits + static_cast<uint64_t>(std::bit_width(z[i]))
                   : quotient + 1 + static_cast<uint64_t>(p);
    }
    if (total < best_bits) best_bits = total, best = p;
  }
  return best;
}

inline void put_rice(BitWriter& w, uint64_t z, int p) {
  const uint64_t quotient = z >> p;
  if (quotient >= static_cast<uint64_t>(kRiceEscape)) {
    for (int i = 0; i < kRiceEscape; ++i) w.bit(true);
    const int length = std::bit_width(z);
    w.bits(static_cast<uint64_t>(length), kEscapeLengthBits);
    w.bits(z, length);
    return;
  }
  for (uint64_t i = 0; i < quotient; ++i) w.bit(true);
  w.bit(false);
  w.bits(z, p);
}

inline bool get_rice(BitReader& r, int p, uint64_t& z) {
  uint64_t quotient;
  if (!r.unary(static_cast<uint64_t>(kRiceEscape), quotient)) return false;
  if (quotient == static_cast<uint64_t>(kRiceEscape)) {
    uint64_t length;
    return r.bits(kEscapeLengthBits, length) && length <= 64 && r.bits(static_cast<int>(length), z);
  }
  uint64_t low;
  if (!r.bits(p, low)) return false;
  z = (quotient << p) | low;
  return true;
}

// The quantum the samples are whole multiples of (0 when there is no step): the smallest step
// between two of the 64 distinct values smallest in magnitude (near zero, where float32 holds a
// converter's levels to a fraction of a step: between large levels its rounding shortens steps),
// made a whole fraction of the largest of those, then fitted by least squares to every sample (so
// that samples of 2^15 quanta and more decode to themselves).
inline double estimate_quantum(const std::vector<float>& samples) {
  std::vector<float> small(samples);
  for (float& x : small) x = x == 0.0f ? 0.0f : x;  // -0 and 0 are one level
  std::sort(small.begin(), small.end());
  small.erase(std::unique(small.begin(), small.end()), small.end());
  std::sort(small.begin(), small.end(), [](float a, float b) { return std::fabs(a) < std::fabs(b); });
  small.resize(std::min<size_t>(small.size(), 64));
  std::sort(small.begin(), small.end());
  double step = 0;
  for (size_t i = 1; i < small.size(); ++i) {
    const double d = static_cast<double>(small[i]) - static_cast<double>(small[i - 1]);
    if (d > 0 && (step == 0 || d < step)) step = d;
  }
  const double top = std::max(std::fabs(static_cast<double>(small.front())), std::fabs(static_cast<double>(small.back())));
  if (step == 0) {  // one small value: the largest sample's magnitude, if all are its multiples
    double largest = 0;
    for (float x : samples) largest = std::max(largest, std::fabs(static_cast<double>(x)));
    return top > 0 ? top : (largest > 0 ? largest : 1.0);  // all zero: any step will do
  }
  const double first = top / std::max(1.0, std::round(top / step));
  double xk = 0, kk = 0;
  for (float x : samples) {
    const double k = std::round(static_cast<double>(x) / first);
    xk += static_cast<double>(x) * k, kk += k * k;
  }
  if (!(kk > 0)) return first;
  // Every sample decodes to itself for a quantum within [(x - h) / k, (x + h) / k], h half its
  // float32 spacing: the middle of those intervals' intersection, when they meet.
  const double fitted = xk / kk;
  double lo = 0, hi = std::numeric_limits<double>::infinity();
  for (float x : samples) {
    const double k = std::round(static_cast<double>(x) / fitted);
    if (k == 0) continue;
    const double h = 0.5 * (static_cast<double>(std::nextafter(std::fabs(x), std::numeric_limits<float>::infinity())) -
                            std::fabs(static_cast<double>(x)));
    const double a = (static_cast<double>(x) - h) / k, b = (static_cast<double>(x) + h) / k;
    lo = std::max(lo, std::min(a, b)), hi = std::min(hi, std::max(a, b));
  }
  return lo <= hi ? 0.5 * (lo + hi) : fitted;
}

}  // namespace detail

using namespace detail;

inline bool is_coded_recording(const void* data, size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(data);
  return bytes >= 4 && p[0] == (kRecordingCodecMagic & 0xFF) && p[1] == ((kRecordingCodecMagic >> 8) & 0xFF) &&
         p[2] == ((kRecordingCodecMagic >> 16) & 0xFF) && p[3] == (kRecordingCodecMagic >> 24);
}

inline size_t coded_recording_samples(const void* data, size_t bytes) {
  if (!is_coded_recording(data, bytes) || bytes < kCodecHeaderBytes) return 0;
  const auto* p = static_cast<const unsigned char*>(data) + 5;
  return static_cast<size_t>(p[0]) | static_cast<size_t>(p[1]) << 8 | static_cast<size_t>(p[2]) << 16 |
         static_cast<size_t>(p[3]) << 24;
}

inline std::string encode_recording(const std::vector<float>& samples) {
  std::string raw(4 * samples.size(), '\0');
  for (size_t i = 0; i < samples.size(); ++i) {
    const uint32_t b = float_bits(samples[i]);
    for (int byte = 0; byte < 4; ++byte) raw[4 * i + byte] = static_cast<char>((b >> (8 * byte)) & 0xFF);
  }
  const size_t n = samples.size();
  if (n < 3 || n > std::numeric_limits<uint32_t>::max()) return raw;
  const double q = estimate_quantum(samples);
  if (!(q > 0) || !std::isfinite(q)) return raw;
  // k_i, and the float32 steps (ulps) between the sample and k_i × q: nearly always 0 when q is
  // the converter's step, so they cost about a bit a sample.
  std::vector<int64_t> k(n);
  std::vector<uint64_t> fix(n);
  for (size_t i = 0; i < n; ++i) {
    const double quanta = std::round(static_cast<double>(samples[i]) / q);
    if (!(std::fabs(quanta) <= static_cast<double>(kMaxQuantaMagnitude))) return raw;
    k[i] = static_cast<int64_t>(quanta);
    const float decoded = sample_of(k[i], q);
    if (!std::isfinite(decoded)) return raw;
    fix[i] = zigzag(static_cast<int64_t>(static_cast<int32_t>(float_bits(samples[i]))) -
                    static_cast<int64_t>(static_cast<int32_t>(float_bits(decoded))));
  }
  std::string out(kCodecHeaderBytes, '\0');
  const uint32_t magic = kRecordingCodecMagic, count = static_cast<uint32_t>(n);
  std::memcpy(out.data(), &magic, 4);  // the layout is little-endian; this host is too (below)
  out[4] = static_cast<char>(kCodecQuantized);
  std::memcpy(out.data() + 5, &count, 4);
  std::memcpy(out.data() + 9, &q, 8);
  if constexpr (std::endian::native == std::endian::big) return raw;
  put_varint(out, zigzag(k[0])), put_varint(out, fix[0]);
  std::vector<uint64_t> d(n);
  for (size_t i = 1; i < n; ++i) d[i] = zigzag(k[i] - k[i - 1]);
  BitWriter w(out);
  for (size_t b = 1; b < n; b += kCodecBlock) {
    const size_t m = std::min(kCodecBlock, n - b);
    const int pd = best_parameter(d.data() + b, m);
    const bool fixes = std::any_of(fix.begin() + static_cast<std::ptrdiff_t>(b),
                                   fix.begin() + static_cast<std::ptrdiff_t>(b + m), [](uint64_t f) { return f != 0; });
    w.bits(static_cast<uint64_t>(pd), kParameterBits), w.bit(fixes);
    for (size_t i = b; i < b + m; ++i) put_rice(w, d[i], pd);
    if (fixes) {
      const int pf = best_parameter(fix.data() + b, m);
      w.bits(static_cast<uint64_t>(pf), kParameterBits);
      for (size_t i = b; i < b + m; ++i) put_rice(w, fix[i], pf);
    }
    if (out.size() >= raw.size()) return raw;
  }
  return out;
}

inline Status decode_recording(const void* data, size_t bytes, size_t max_samples, std::vector<float>& out) {
  out.clear();
  const auto* p = static_cast<const unsigned char*>(data);
  if (!is_coded_recording(data, bytes)) return Status::Error("not a coded recording (no codec magic)");
  if (bytes < kCodecHeaderBytes) {
    return Status::Error("coded recording of " + std::to_string(bytes) + " bytes is shorter than its header (" +
                         std::to_string(kCodecHeaderBytes) + ")");
  }
  if constexpr (std::endian::native == std::endian::big) return Status::Error("coded recordings need a little-endian host");
  if (p[4] != kCodecQuantized) return Status::Error("unknown recording codec " + std::to_string(p[4]));
  uint32_t n;
  double q;
  std::memcpy(&n, p + 5, 4);
  std::memcpy(&q, p + 9, 8);
  if (n < 3 || n > max_samples) {
    return Status::Error("coded recording of " + std::to_string(n) + " samples: must hold 3 to " +
                         std::to_string(max_samples));
  }
  if (!(q > 0) || !std::isfinite(q)) return Status::Error("coded recording's quantum is not a finite number > 0");
  BitReader reader(p + kCodecHeaderBytes, bytes - kCodecHeaderBytes);
  const auto corrupt = [&](size_t i) {
    out.clear();
    return Status::Error("coded recording is corrupt at sample " + std::to_string(i));
  };
  std::vector<int64_t> k(n);
  uint64_t z0, f0;
  if (!reader.varint(z0) || !reader.varint(f0)) return corrupt(0);
  k[0] = unzigzag(z0);
  out.resize(n);
  const auto sample = [&](size_t i, uint64_t fix) {
    if (std::llabs(k[i]) > kMaxQuantaMagnitude) return false;
    const int64_t bits = static_cast<int64_t>(static_cast<int32_t>(float_bits(sample_of(k[i], q)))) + unzigzag(fix);
    if (bits < std::numeric_limits<int32_t>::min() || bits > std::numeric_limits<int32_t>::max()) return false;
    out[i] = std::bit_cast<float>(static_cast<uint32_t>(static_cast<int32_t>(bits)));
    return std::isfinite(out[i]);
  };
  if (!sample(0, f0)) return corrupt(0);
  for (size_t b = 1; b < n; b += kCodecBlock) {
    const size_t m = std::min(kCodecBlock, static_cast<size_t>(n) - b);
    uint64_t pd, pf = 0;
    bool fixes;
    if (!reader.bits(kParameterBits, pd) || pd > kMaxRiceParameter || !reader.bit(fixes)) return corrupt(b);
    for (size_t i = b; i < b + m; ++i) {
      uint64_t zd;
      if (!get_rice(reader, static_cast<int>(pd), zd)) return corrupt(i);
      // k_i = k_(i-1) + d_i, every term bounded so that nothing overflows.
      const int64_t step = unzigzag(zd);
      if (std::llabs(step) > 2 * kMaxQuantaMagnitude) return corrupt(i);
      k[i] = k[i - 1] + step;
    }
    if (fixes && (!reader.bits(kParameterBits, pf) || pf > kMaxRiceParameter)) return corrupt(b);
    for (size_t i = b; i < b + m; ++i) {
      uint64_t fix = 0;
      if (fixes && !get_rice(reader, static_cast<int>(pf), fix)) return corrupt(i);
      if (!sample(i, fix)) return corrupt(i);
    }
  }
  return Status::Ok();
}

}  // namespace railcm::bench::previous
