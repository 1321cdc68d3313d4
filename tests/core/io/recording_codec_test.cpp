// The recording codec against what loggers write: samples that are whole multiples of a
// converter's step come back bit for bit and smaller; anything else is kept raw; a coded BLOB
// that was tampered with fails with a message or decodes to finite samples, never more than the
// limit, whatever its bytes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "core/io/recording_codec.hpp"

namespace railcm {
namespace {

// A passage-like signal (pulses, ringing, noise) as a logger of `bits` over ±range_g stores it.
std::vector<float> logged(size_t n, int bits, double range_g, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.05);
  const double step = 2 * range_g * 9.80665 / std::ldexp(1.0, bits);
  std::vector<float> x(n);
  for (size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / 2000.0;
    const double v = 3.0 * std::sin(2 * M_PI * 7 * t) * std::exp(-std::fmod(t, 0.4) * 8) +
                     40.0 * std::sin(2 * M_PI * 450 * t) * std::exp(-std::fmod(t, 0.4) * 200) + noise(rng);
    x[i] = static_cast<float>(std::round(v / step) * step);
  }
  return x;
}

std::vector<float> decoded(const std::string& bytes) {
  std::vector<float> out;
  const Status s = decode_recording(bytes.data(), bytes.size(), 1 << 22, out);
  EXPECT_TRUE(s.ok()) << s.message();
  return out;
}

TEST(RecordingCodec, ConverterStepsComeBackBitForBitAndSmaller) {
  for (int bits : {16, 24}) {
    const std::vector<float> x = logged(16000, bits, 50, 7 + bits);
    const std::string coded = encode_recording(x);
    ASSERT_TRUE(is_coded_recording(coded.data(), coded.size())) << bits;
    const std::vector<float> back = decoded(coded);
    ASSERT_EQ(back.size(), x.size());
    EXPECT_EQ(std::memcmp(back.data(), x.data(), 4 * x.size()), 0) << bits;
    const double ratio = 4.0 * static_cast<double>(x.size()) / static_cast<double>(coded.size());
    std::printf("[ figures ] %d-bit logger, 16000 samples: %.2f x smaller than float32\n", bits, ratio);
    // 0.05 m/s² of noise is 3 steps of a 16-bit converter but 860 of a 24-bit one: about 13 bits of
    // it are left to code a sample.
    EXPECT_GE(ratio, bits == 16 ? 3.0 : 1.8) << bits;
  }
}

TEST(RecordingCodec, AnySamplesComeBackExactlyAndNeverLarger) {
  std::mt19937_64 rng(3);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  std::vector<float> x(5000);
  for (float& v : x) v = noise(rng) * 1e3f;  // on no converter's grid
  const std::string bytes = encode_recording(x);
  EXPECT_LE(bytes.size(), 4 * x.size());
  if (is_coded_recording(bytes.data(), bytes.size())) {
    EXPECT_EQ(decoded(bytes), x);
  } else {
    ASSERT_EQ(bytes.size(), 4 * x.size());
    EXPECT_EQ(std::memcmp(bytes.data(), x.data(), bytes.size()), 0);
  }
  // Too short to code, or constant.
  EXPECT_EQ(encode_recording({1.0f, 2.0f}).size(), 8u);
  const std::vector<float> flat(1000, 0.25f);
  EXPECT_EQ(decoded(encode_recording(flat)), flat);
}

TEST(RecordingCodec, NoFiniteRawRecordingLooksCoded) {
  // The magic is a NaN: no raw recording, whose samples are finite, starts with it.
  float magic;
  std::memcpy(&magic, &kRecordingCodecMagic, 4);
  EXPECT_TRUE(std::isnan(magic));
  const std::vector<float> x = logged(100, 16, 50, 1);
  const std::string raw(reinterpret_cast<const char*>(x.data()), 4 * x.size());
  EXPECT_FALSE(is_coded_recording(raw.data(), raw.size()));
}

TEST(RecordingCodec, MalformedCodedRecordingsAreRefusedNamingWhy) {
  const std::string coded = encode_recording(logged(3000, 24, 100, 2));
  ASSERT_TRUE(is_coded_recording(coded.data(), coded.size()));
  std::vector<float> out;
  auto refused = [&](std::string bytes, size_t max, const char* fragment) {
    const Status s = decode_recording(bytes.data(), bytes.size(), max, out);
    EXPECT_FALSE(s.ok());
    EXPECT_NE(s.message().find(fragment), std::string::npos) << s.message();
    EXPECT_TRUE(out.empty());
  };
  refused(coded.substr(0, 10), 1 << 22, "shorter than its header");
  refused(coded.substr(0, coded.size() / 2), 1 << 22, "corrupt at sample");
  refused(coded, 2999, "must hold 3 to 2999");
  std::string codec = coded;
  codec[4] = 9;
  refused(codec, 1 << 22, "unknown recording codec 9");
  std::string quantum = coded;
  const double nan = std::nan("");
  std::memcpy(quantum.data() + 9, &nan, 8);
  refused(quantum, 1 << 22, "quantum");
}

TEST(RecordingCodec, TamperedBytesNeverCrashOrOverrun) {
  const std::string coded = encode_recording(logged(4000, 16, 50, 4));
  std::mt19937_64 rng(11);
  int refused = 0, accepted = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string bytes = coded;
    const int edits = 1 + static_cast<int>(rng() % 8);
    for (int e = 0; e < edits; ++e) {
      const size_t at = 4 + rng() % (bytes.size() - 4);  // past the magic
      bytes[at] = static_cast<char>(rng());
    }
    if (rng() % 4 == 0) bytes.resize(rng() % bytes.size());
    std::vector<float> out;
    const Status s = decode_recording(bytes.data(), bytes.size(), 8000, out);
    if (!s.ok()) {
      ++refused;
      EXPECT_TRUE(out.empty());
      continue;
    }
    ++accepted;
    EXPECT_LE(out.size(), 8000u);
    for (float v : out) ASSERT_TRUE(std::isfinite(v));
  }
  EXPECT_GT(refused, 0);
  std::printf("[ figures ] 3000 tampered BLOBs: %d refused, %d decoded to finite samples\n", refused, accepted);
}

}  // namespace
}  // namespace railcm
