// A lossless compressed form of a float32 recording whose samples are whole multiples of one
// quantum: what a logger's 16- or 24-bit converter gives once scaled to m/s². Real recordings are
// such; a recording that is not is kept as it is (raw float32).
//
// Layout, little-endian:
//   bytes 0-3   magic: the float32 NaN 0x7FC05243 (bytes 43 52 C0 7F). A raw recording holds
//               finite samples only, so no raw recording starts with it.
//   byte  4     codec: 2 (quantized samples, differences Rice-coded in blocks whose low bits,
//               quotients and escapes lie apart; codec 1 interleaved them and is not read)
//   bytes 5-8   the number of samples n (uint32)
//   bytes 9-16  the quantum q (float64, finite, > 0)
//   then        k_0 (sample i is the float32 nearest to k_i × q, moved by c_i float32 steps in
//               the order of float32 values, -0 one step below +0) and c_0, as zigzag LEB128
//               varints; then a bit stream: from sample 1 on, blocks of
//               kCodecBlock samples (the last may be shorter), each
//                 a Rice parameter p (kParameterBits bits, at most kMaxRiceParameter) and a bit
//                 that says whether the block has corrections;
//                 the differences z_i = zigzag(k_i − k_(i−1)) as a Rice block of parameter p;
//                 when flagged, a parameter and the block's zigzag(c_i) as a Rice block.
//               A Rice block of m values: the p low bits of each value, one after the other; then
//               each value's quotient z >> p in unary (that many ones, then a zero), or, for a
//               quotient of kRiceEscape or more, kRiceEscape ones (an escape); then, for each
//               escaped value in order, z's bit length in kEscapeLengthBits bits and z in that many
//               bits (its low bits above are then not read).
//               Bits are packed from the least significant bit of each byte; the last byte is
//               padded with zeros. The corrections are what keeps any recording exact: they are
//               0 for a converter's samples once q is its step.
// Why the layout: a block's low bits are fixed-width fields, each read on its own, and its
// quotients are the runs between the zeros of a word, found one after the other without waiting
// for the previous code's length (core/io/bit_stream.hpp); interleaved, every code waited for the
// one before and decoding took twice as long.
// The decoder trusts nothing: every count, length, parameter and value is checked, and a
// recording decodes to at most the sample limit it is given. Whether the stream held a block is
// checked once the block is read (past its end the stream reads as zeros), so a corrupt
// recording is reported at its first bad sample, or at the first sample of the block in which
// its stream ends or a parameter is out of range.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/status.hpp"

namespace railcm {

inline constexpr uint32_t kRecordingCodecMagic = 0x7FC05243u;
inline constexpr uint8_t kCodecQuantized = 2;
inline constexpr size_t kCodecHeaderBytes = 17;
inline constexpr size_t kCodecBlock = 32;
inline constexpr int kParameterBits = 6;
inline constexpr int kMaxRiceParameter = 40;
inline constexpr int kRiceEscape = 16;
inline constexpr int kEscapeLengthBits = 7;
// |k| above this is not coded (a sample at 2^40 quanta is beyond any converter).
inline constexpr int64_t kMaxQuantaMagnitude = int64_t{1} << 40;

// Whether the bytes start with the codec's magic (then they are to be decoded, not read as
// float32 samples).
bool is_coded_recording(const void* data, size_t bytes);

// The sample count a coded recording's header states (0 when the header is incomplete).
size_t coded_recording_samples(const void* data, size_t bytes);

// The recording coded when its samples are whole multiples of one quantum and the coded form is
// smaller; otherwise its raw float32 bytes (little-endian). Finite samples only.
std::string encode_recording(const std::vector<float>& samples);

// The samples of a coded recording. Fails, saying why, on anything malformed or on more than
// max_samples samples.
Status decode_recording(const void* data, size_t bytes, size_t max_samples, std::vector<float>& out);

}  // namespace railcm
