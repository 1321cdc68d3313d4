#include "core/io/recording_codec.hpp"

#include "core/io/bit_stream.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

namespace railcm {
namespace {

uint64_t zigzag(int64_t v) { return (static_cast<uint64_t>(v) << 1) ^ static_cast<uint64_t>(v >> 63); }
int64_t unzigzag(uint64_t z) { return static_cast<int64_t>(z >> 1) ^ -static_cast<int64_t>(z & 1); }

uint32_t float_bits(float x) { return std::bit_cast<uint32_t>(x); }

// A float32's place among all float32 values in their order, -0 just below +0: corrections count
// float32 steps in this order, so that -0 is one step from +0 (not 2^31 as in the bit patterns).
int64_t ordered(uint32_t bits) {
  const int64_t sign = static_cast<int64_t>(static_cast<int32_t>(bits) >> 31);
  return static_cast<int64_t>(bits & 0x7FFFFFFFu) ^ sign;
}
// The float32 bit pattern at place o, which lies in [-2^31, 2^31).
uint32_t from_ordered(int64_t o) {
  const int64_t sign = o >> 63;
  return static_cast<uint32_t>(static_cast<uint64_t>(o ^ sign) | (static_cast<uint64_t>(sign) & 0x80000000u));
}

// The float32 a sample of k quanta decodes to.
float sample_of(int64_t k, double q) { return static_cast<float>(static_cast<double>(k) * q); }

// A zigzag LEB128 varint of at most 10 bytes at data[at], moving at past it.
bool read_varint(const unsigned char* data, size_t bytes, size_t& at, uint64_t& v) {
  v = 0;
  for (int shift = 0; shift < 64; shift += 7) {
    if (at >= bytes) return false;
    const uint8_t c = data[at++];
    v |= static_cast<uint64_t>(c & 0x7Fu) << shift;
    if ((c & 0x80u) == 0) return true;
  }
  return false;
}

void put_varint(std::string& out, uint64_t v) {
  while (v >= 0x80) out.push_back(static_cast<char>((v & 0x7F) | 0x80)), v >>= 7;
  out.push_back(static_cast<char>(v));
}

// The bits a block's m values cost with Rice parameter p: each its p low bits and its quotient in
// unary, or, from kRiceEscape on, kRiceEscape ones and the value after its bit length.
uint64_t rice_cost(const uint64_t* z, size_t m, int p) {
  uint64_t total = 0;
  for (size_t i = 0; i < m; ++i) {
    const uint64_t quotient = z[i] >> p;
    total += static_cast<uint64_t>(p) +
             (quotient >= static_cast<uint64_t>(kRiceEscape)
                  ? kRiceEscape + kEscapeLengthBits + static_cast<uint64_t>(std::bit_width(z[i]))
                  : quotient + 1);
  }
  return total;
}

// The Rice parameter that codes the block's values in the fewest bits. The cost falls and then
// rises with p, its minimum near log2 of the values' mean: the parameters from 3 below that to 3
// above are tried, then more outwards while the cost keeps falling.
int best_parameter(const uint64_t* z, size_t m) {
  uint64_t sum = 0;
  for (size_t i = 0; i < m; ++i) sum += std::min<uint64_t>(z[i], uint64_t{1} << 50);
  const int guess = std::bit_width(sum / std::max<size_t>(m, 1));
  const int lo = std::max(0, guess - 3), hi = std::min(kMaxRiceParameter, guess + 3);
  int best = lo;
  uint64_t best_bits = std::numeric_limits<uint64_t>::max();
  for (int p = lo; p <= hi; ++p) {
    const uint64_t bits = rice_cost(z, m, p);
    if (bits < best_bits) best_bits = bits, best = p;
  }
  for (int p = lo - 1; p >= 0 && best == p + 1; --p) {
    const uint64_t bits = rice_cost(z, m, p);
    if (bits < best_bits) best_bits = bits, best = p;
  }
  for (int p = hi + 1; p <= kMaxRiceParameter && best == p - 1; ++p) {
    const uint64_t bits = rice_cost(z, m, p);
    if (bits < best_bits) best_bits = bits, best = p;
  }
  return best;
}

// A block's m values with parameter p, as the header lays them out: the p low bits of each, the
// quotients in unary (an escape: kRiceEscape ones), then each escaped value's bit length and bits.
void put_rice_block(BitWriter& w, const uint64_t* z, size_t m, int p) {
  for (size_t i = 0; i < m; ++i) w.bits(z[i], p);
  for (size_t i = 0; i < m; ++i) {
    const uint64_t quotient = z[i] >> p;
    if (quotient >= static_cast<uint64_t>(kRiceEscape)) {
      w.ones(kRiceEscape);
    } else {
      w.ones(static_cast<int>(quotient));
      w.bits(0, 1);
    }
  }
  for (size_t i = 0; i < m; ++i) {
    if ((z[i] >> p) < static_cast<uint64_t>(kRiceEscape)) continue;
    const int length = std::bit_width(z[i]);
    w.bits(static_cast<uint64_t>(length), kEscapeLengthBits);
    w.bits(z[i], length);
  }
}

// The m values of a block laid out as put_rice_block writes them; false only when an escape
// states a length over 64 bits.
bool get_rice_block(BitReader& r, size_t m, int p, uint64_t* z) {
  uint32_t quotient[kCodecBlock];
  r.fixed(p, m, z);
  r.unary(m, kRiceEscape, quotient);
  for (size_t i = 0; i < m; ++i) {
    if (quotient[i] < static_cast<uint32_t>(kRiceEscape)) {
      z[i] |= static_cast<uint64_t>(quotient[i]) << p;
      continue;
    }
    const int length = static_cast<int>(r.bits(kEscapeLengthBits));
    if (length > 64) return false;
    const int low = std::min(length, 32);
    z[i] = r.bits(low);
    z[i] |= r.bits(length - low) << low;
  }
  return true;
}

// The quantum the samples are whole multiples of (0 when there is no step): the smallest step
// between two of the 64 distinct values smallest in magnitude (near zero, where float32 holds a
// converter's levels to a fraction of a step: between large levels its rounding shortens steps),
// made a whole fraction of the largest of those, then fitted by least squares to every sample (so
// that samples of 2^15 quanta and more decode to themselves).
double estimate_quantum(const std::vector<float>& samples) {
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

}  // namespace

bool is_coded_recording(const void* data, size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(data);
  return bytes >= 4 && p[0] == (kRecordingCodecMagic & 0xFF) && p[1] == ((kRecordingCodecMagic >> 8) & 0xFF) &&
         p[2] == ((kRecordingCodecMagic >> 16) & 0xFF) && p[3] == (kRecordingCodecMagic >> 24);
}

size_t coded_recording_samples(const void* data, size_t bytes) {
  if (!is_coded_recording(data, bytes) || bytes < kCodecHeaderBytes) return 0;
  const auto* p = static_cast<const unsigned char*>(data) + 5;
  return static_cast<size_t>(p[0]) | static_cast<size_t>(p[1]) << 8 | static_cast<size_t>(p[2]) << 16 |
         static_cast<size_t>(p[3]) << 24;
}

std::string encode_recording(const std::vector<float>& samples) {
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
    fix[i] = zigzag(ordered(float_bits(samples[i])) - ordered(float_bits(decoded)));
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
    w.bits(static_cast<uint64_t>(pd), kParameterBits), w.bits(fixes ? 1 : 0, 1);
    put_rice_block(w, d.data() + b, m, pd);
    if (fixes) {
      const int pf = best_parameter(fix.data() + b, m);
      w.bits(static_cast<uint64_t>(pf), kParameterBits);
      put_rice_block(w, fix.data() + b, m, pf);
    }
    if (out.size() >= raw.size()) return raw;
  }
  w.flush();
  if (out.size() >= raw.size()) return raw;
  // The coded form only if it gives the samples back bit for bit.
  std::vector<float> back;
  if (!decode_recording(out.data(), out.size(), n, back).ok() || std::memcmp(back.data(), samples.data(), 4 * n) != 0) {
    return raw;
  }
  return out;
}

namespace {

// Sample i of a block: the float32 nearest to k × q, moved by the correction's float32 steps.
// False when k, or the sample made, is out of bounds.
bool make_sample(int64_t k, uint64_t fix, double q, float& out) {
  if (k > kMaxQuantaMagnitude || k < -kMaxQuantaMagnitude) return false;
  const int64_t step = unzigzag(fix);
  if (step < -(int64_t{1} << 32) || step > (int64_t{1} << 32)) return false;
  const int64_t place = ordered(float_bits(sample_of(k, q))) + step;
  if (place < std::numeric_limits<int32_t>::min() || place > std::numeric_limits<int32_t>::max()) return false;
  out = std::bit_cast<float>(from_ordered(place));
  return std::isfinite(out);
}

// The first j whose step z[j] or sum k_j lies out of bounds, k_before being k_(j-1) of the
// first; m when none does.
size_t first_out_of_bounds(const uint64_t* z, size_t m, int64_t k) {
  for (size_t j = 0; j < m; ++j) {
    const int64_t step = unzigzag(z[j]);
    if (step > 2 * kMaxQuantaMagnitude || step < -2 * kMaxQuantaMagnitude) return j;
    k += step;
    if (k > kMaxQuantaMagnitude || k < -kMaxQuantaMagnitude) return j;
  }
  return m;
}

// Decodes the block of m samples from out[b] on, k_(b-1) in k; returns the index of the first
// bad sample (the block's first when the stream ends inside it), or b + m when all are good.
size_t decode_block(BitReader& reader, size_t b, size_t m, double q, int64_t& k, float* out) {
  const int pd = static_cast<int>(reader.bits(kParameterBits));
  const bool fixes = reader.bits(1) != 0;
  if (pd > kMaxRiceParameter) return b;
  uint64_t z[kCodecBlock];
  int64_t ks[kCodecBlock];
  if (!get_rice_block(reader, m, pd, z)) return b;
  // k_i = k_(i-1) + d_i. Steps below 2^40 in magnitude (all of a converter's) cannot overflow
  // within a block; then only the sums are bounded. Anything else is checked one by one.
  const int64_t k_before = k;
  uint64_t large = 0;
  for (size_t j = 0; j < m; ++j) large |= z[j] >> 41;
  if (large != 0) {
    if (const size_t j = first_out_of_bounds(z, m, k); j < m) return b + j;
  }
  // The sums, bounded, and the samples k × q they make, finite, in one pass.
  uint64_t outside = 0;
  uint32_t non_finite = 0;
  for (size_t j = 0; j < m; ++j) {
    k = static_cast<int64_t>(static_cast<uint64_t>(k) + static_cast<uint64_t>(unzigzag(z[j])));
    ks[j] = k;
    outside |= (static_cast<uint64_t>(k) + static_cast<uint64_t>(kMaxQuantaMagnitude)) >> 41;
    out[b + j] = sample_of(k, q);
  }
  // |k| <= kMaxQuantaMagnitude: with a quantum small enough (any converter's), every k × q is
  // a finite float32; otherwise each is checked.
  if (q > std::numeric_limits<float>::max() / 0x1p41) {
    for (size_t j = 0; j < m; ++j) non_finite |= (~float_bits(out[b + j]) & 0x7F800000u) == 0 ? 1u : 0u;
  }
  if (outside != 0) {
    if (const size_t j = first_out_of_bounds(z, m, k_before); j < m) return b + j;
  }
  const bool finite = non_finite == 0;
  if (!fixes) {
    if (finite) return reader.overran() ? b : b + m;
    for (size_t j = 0; j < m; ++j) {
      if (!std::isfinite(out[b + j])) return b + j;
    }
    return b;
  }
  const int pf = static_cast<int>(reader.bits(kParameterBits));
  if (pf > kMaxRiceParameter || !get_rice_block(reader, m, pf, z)) return b;
  // Each sample moved by its correction's float32 steps (summed without overflow), then its place
  // checked to be a float32's and the sample finite.
  uint64_t bad = 0;
  for (size_t j = 0; j < m; ++j) {
    const uint64_t place = static_cast<uint64_t>(ordered(float_bits(out[b + j]))) + static_cast<uint64_t>(unzigzag(z[j]));
    bad |= (place + (uint64_t{1} << 31)) >> 32;
    const uint32_t moved = from_ordered(static_cast<int64_t>(place));
    bad |= (~moved & 0x7F800000u) == 0 ? 1u : 0u;
    out[b + j] = std::bit_cast<float>(moved);
  }
  if (bad != 0) {
    for (size_t j = 0; j < m; ++j) {
      if (!make_sample(ks[j], z[j], q, out[b + j])) return b + j;
    }
  }
  return reader.overran() ? b : b + m;
}

}  // namespace

Status decode_recording(const void* data, size_t bytes, size_t max_samples, std::vector<float>& out) {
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
  const auto corrupt = [&](size_t i) {
    out.clear();
    return Status::Error("coded recording is corrupt at sample " + std::to_string(i));
  };
  size_t at = kCodecHeaderBytes;
  uint64_t z0, f0;
  if (!read_varint(p, bytes, at, z0) || !read_varint(p, bytes, at, f0)) return corrupt(0);
  if (z0 > 2 * static_cast<uint64_t>(kMaxQuantaMagnitude)) return corrupt(0);
  int64_t k = unzigzag(z0);
  out.resize(n);
  if (!make_sample(k, f0, q, out[0])) return corrupt(0);
  BitReader reader(p + at, bytes - at);
  for (size_t b = 1; b < n; b += kCodecBlock) {
    const size_t m = std::min(kCodecBlock, static_cast<size_t>(n) - b);
    const size_t bad = decode_block(reader, b, m, q, k, out.data());
    if (bad != b + m) return corrupt(bad);
  }
  return Status::Ok();
}

}  // namespace railcm
