// Bit streams for the recording codec: bits packed from the least significant bit of each byte,
// little-endian (as is every host the codec runs on: it refuses a big-endian one).
//   BitWriter appends fields of up to 64 bits through a 64-bit accumulator.
//   BitReader reads fields, runs of fixed-width fields and runs of unary codes from a 64-bit
//   buffer refilled 8 bytes at a time. Past the end it reads zeros, with which every field and
//   code ends; a caller asks overran() once per run rather than checking every read.
#pragma once

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

namespace railcm {

class BitWriter {
 public:
  explicit BitWriter(std::string& out) : out_(out) {}
  // The count (<= 64) low bits of v.
  void bits(uint64_t v, int count) {
    if (count > 32) {
      bits(v & 0xFFFFFFFFu, 32);
      bits(v >> 32, count - 32);
      return;
    }
    if (count == 0) return;
    acc_ |= (v & (~uint64_t{0} >> (64 - count))) << used_;
    used_ += count;
    while (used_ >= 8) {
      out_.push_back(static_cast<char>(acc_ & 0xFF));
      acc_ >>= 8;
      used_ -= 8;
    }
  }
  void ones(int count) {
    for (; count > 32; count -= 32) bits(~uint64_t{0}, 32);
    bits(~uint64_t{0}, count);
  }
  // Writes the last, partly filled byte (its high bits zero).
  void flush() {
    if (used_ > 0) out_.push_back(static_cast<char>(acc_ & 0xFF));
    acc_ = 0, used_ = 0;
  }

 private:
  std::string& out_;
  uint64_t acc_ = 0;
  int used_ = 0;  // bits in acc_, < 8 between calls
};

class BitReader {
 public:
  BitReader(const unsigned char* data, size_t bytes) : data_(data), bytes_(bytes) { refill(); }

  // count <= 56 (what a refill leaves at least).
  uint64_t bits(int count) {
    if (count_ < count) refill();
    const uint64_t v = buffer_ & ((uint64_t{1} << count) - 1);
    drop(count);
    return v;
  }

  // m fields of `width` (<= 56) bits each into out, read straight from the bytes at their bit
  // offsets (each independent of the one before) where the stream holds them all.
  void fixed(int width, size_t m, uint64_t* out) {
    const size_t start = position(), end = start + m * static_cast<size_t>(width);
    if (end + 64 > 8 * bytes_) {
      for (size_t j = 0; j < m; ++j) out[j] = bits(width);
      return;
    }
    const uint64_t mask = (uint64_t{1} << width) - 1;
    for (size_t j = 0; j < m; ++j) {
      const size_t at = start + j * static_cast<size_t>(width);
      uint64_t w;
      std::memcpy(&w, data_ + at / 8, 8);
      out[j] = (w >> (at % 8)) & mask;
    }
    seek(end);
  }

  // m unary codes into q: a code is q ones ended by a zero, or `limit` (<= 32) ones without a
  // zero, given as limit. The codes' ends are the zeros of a 56-bit window, found one after the
  // other in a copy with the zeros as ones (each step clears the lowest), so that a code's length
  // does not wait for the one before.
  void unary(size_t m, int limit, uint32_t* q) {
    constexpr int kWindow = 56;
    size_t j = 0;
    while (j < m) {
      refill();
      uint64_t ends = ~buffer_ & ((uint64_t{1} << kWindow) - 1);
      int used = 0;
      while (j < m) {
        const int end = ends == 0 ? kWindow : std::countr_zero(ends);
        if (end - used >= limit) {  // an escape: limit ones
          q[j++] = static_cast<uint32_t>(limit);
          used += limit;
          continue;
        }
        if (ends == 0) break;  // the window's last ones: the code goes on in the next window
        q[j++] = static_cast<uint32_t>(end - used);
        used = end + 1;
        ends &= ends - 1;
      }
      drop(used);
    }
  }

  // Whether more bits were read than the stream holds.
  bool overran() const { return position() > 8 * bytes_; }

 private:
  size_t position() const { return 8 * at_ - static_cast<size_t>(count_); }
  void seek(size_t bit) {
    at_ = bit / 8, buffer_ = 0, count_ = 0;
    refill();
    drop(static_cast<int>(bit % 8));
  }
  void drop(int count) { buffer_ >>= count, count_ -= count; }
  // Tops the buffer up to 56 to 63 bits. The bits above count_ are the stream's next ones (or
  // zeros): OR-ing them in again is harmless.
  void refill() {
    uint64_t w = 0;
    if (at_ + 8 <= bytes_) {
      std::memcpy(&w, data_ + at_, 8);
    } else if (at_ < bytes_) {
      std::memcpy(&w, data_ + at_, bytes_ - at_);
    }
    buffer_ |= w << count_;
    at_ += static_cast<size_t>(63 - count_) >> 3;
    count_ |= 56;
  }

  const unsigned char* data_;
  size_t bytes_, at_ = 0;  // at_: the next byte to load
  uint64_t buffer_ = 0;
  int count_ = 0;          // bits of the stream in buffer_
};

}  // namespace railcm
