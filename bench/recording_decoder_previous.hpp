// The recording decoder as it was before the one in core/io/recording_codec.cpp: a bit reader
// that loads a word per read (a bounded copy of up to 8 bytes) and checks every read against
// the end. bench_recording_codec times it beside the current decoder on the same coded bytes,
// which both must decode to the same samples. Header only: bench/*.cpp are one executable each.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "core/io/recording_codec.hpp"

namespace railcm::bench::previous {
namespace detail {

inline uint64_t zigzag(int64_t v) { return (static_cast<uint64_t>(v) << 1) ^ static_cast<uint64_t>(v >> 63); }
inline int64_t unzigzag(uint64_t z) { return static_cast<int64_t>(z >> 1) ^ -static_cast<int64_t>(z & 1); }

inline uint32_t float_bits(float x) { return std::bit_cast<uint32_t>(x); }

// The float32 a sample of k quanta decodes to.
inline float sample_of(int64_t k, double q) { return static_cast<float>(static_cast<double>(k) * q); }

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

}  // namespace detail

using namespace detail;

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
