#include "core/monitor/impact_times.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace railcm {
namespace {

constexpr double kFs = 2000;

// A recording like a train's at a degraded crossing: white noise, a slow quasi-static wave, and
// at each strike a P2-like burst (60 Hz, 5 ms) under a P1-like one (500 Hz, 0.7 ms) of its own
// amplitude.
Vec recording(const std::vector<double>& strikes, const std::vector<double>& amplitudes, double noise) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> white(0.0, noise);
  Vec x(static_cast<Eigen::Index>(4 * kFs));
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double t = static_cast<double>(i) / kFs;
    x[i] = white(rng) + 2.0 * std::sin(2 * M_PI * 3.0 * t);
    for (size_t k = 0; k < strikes.size(); ++k) {
      const double tau = t - strikes[k];
      x[i] += 50.0 * std::exp(-tau * tau / (2 * 25e-6)) * std::cos(2 * M_PI * 60 * tau);
      x[i] += amplitudes[k] * std::exp(-tau * tau / (2 * 0.49e-6)) * std::cos(2 * M_PI * 500 * tau + 0.4);
    }
  }
  return x;
}

TEST(ImpactTimes, FindsEveryStrikeOnceAtItsTime) {
  // Bogies: two strikes 60 ms apart (2.5 m at 150 km/h), pairs 0.4 s apart; amplitudes vary by 3x.
  const std::vector<double> strikes = {0.50, 0.56, 0.96, 1.02, 1.70, 1.76, 2.16, 2.22, 3.0, 3.06};
  const std::vector<double> amplitudes = {400, 900, 300, 600, 1200, 500, 450, 700, 350, 800};
  const std::vector<double> found = impact_times(recording(strikes, amplitudes, 0.05), kFs);
  ASSERT_EQ(found.size(), strikes.size());
  for (size_t k = 0; k < strikes.size(); ++k) EXPECT_NEAR(found[k], strikes[k], 1.5e-3) << k;
}

TEST(ImpactTimes, ClippedStrikesStillCount) {
  const std::vector<double> strikes = {0.5, 0.56, 1.5, 1.56, 2.5, 2.56};
  const std::vector<double> amplitudes = {1500, 900, 1300, 1100, 1600, 1000};
  const Vec clipped = recording(strikes, amplitudes, 0.05).cwiseMin(490.0).cwiseMax(-490.0);
  const std::vector<double> found = impact_times(clipped, kFs);
  ASSERT_EQ(found.size(), strikes.size());
  for (size_t k = 0; k < strikes.size(); ++k) EXPECT_NEAR(found[k], strikes[k], 1.5e-3) << k;
}

TEST(ImpactTimes, NoiseAndTheQuasiStaticWaveAloneHaveNone) {
  EXPECT_TRUE(impact_times(recording({}, {}, 0.05), kFs).empty());
  EXPECT_TRUE(impact_times(Vec::Zero(8000), kFs).empty());
}

TEST(ImpactTimes, TooLowARateOrTooShortShowsNone) {
  const Vec x = recording({1.0, 2.0}, {900, 900}, 0.05);
  EXPECT_TRUE(impact_times(x, 400).empty());  // below 2.5 x the high-pass
  EXPECT_TRUE(impact_times(x.head(2), kFs).empty());
}

}  // namespace
}  // namespace railcm
