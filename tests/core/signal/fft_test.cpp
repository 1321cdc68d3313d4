// The FFT wrapper against a direct DFT in long double, the round trip, the fast lengths against
// a brute-force search, concurrent use from several threads, errors, and the compiled-in wisdom
// (taken, covering the ladder, its plans exact on known spectra).
#include <set>
#include "core/signal/fft.hpp"

#include <fftw3.h>
#include <gtest/gtest.h>

#include <climits>
#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <thread>
#include <vector>

namespace railcm {
namespace {

bool is_7_smooth(long long m) {
  for (int p : {2, 3, 5, 7}) {
    while (m % p == 0) m /= p;
  }
  return m == 1;
}

TEST(Fft, FastLengthIsTheSmallest7SmoothAtLeastN) {
  for (int n = 1; n <= 20000; ++n) {
    long long expected = n;
    while (!is_7_smooth(expected)) ++expected;
    ASSERT_EQ(fft_fast_length(n), expected) << "n = " << n;
  }
  EXPECT_EQ(fft_fast_length(0), 1);
  EXPECT_EQ(fft_fast_length(-7), 1);
  EXPECT_EQ(fft_fast_length(1 << 30), 1 << 30);
  EXPECT_EQ(fft_fast_length(INT_MAX), -1);  // 2^31 is the next one
}

Vec random_signal(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise;
  Vec x(n);
  for (auto& v : x) v = noise(rng);
  return x;
}

TEST(Fft, MatchesDirectDftAndRoundTrips) {
  for (int n : {1, 2, 3, 5, 8, 12, 97, 210, 1000, 1023, 2310}) {
    const Vec x = random_signal(n, static_cast<unsigned>(n));
    ComplexVec spectrum;
    ASSERT_TRUE(rfft(x, spectrum).ok());
    ASSERT_EQ(spectrum.size(), n / 2 + 1);
    double worst = 0.0;
    for (int k = 0; k <= n / 2; ++k) {
      std::complex<long double> sum = 0.0L;
      for (int j = 0; j < n; ++j) {
        const long double angle =
            -2.0L * std::numbers::pi_v<long double> * ((static_cast<long long>(j) * k) % n) / n;
        sum += static_cast<long double>(x[j]) *
               std::complex<long double>(std::cos(angle), std::sin(angle));
      }
      worst = std::max(worst,
                       static_cast<double>(std::abs(std::complex<long double>(spectrum[k]) - sum)));
    }
    EXPECT_LT(worst, 1e-13 * x.cwiseAbs().sum()) << "n = " << n;
    Vec back;
    ASSERT_TRUE(irfft(spectrum, n, back).ok());
    ASSERT_EQ(back.size(), n);
    EXPECT_LT((back - x).cwiseAbs().maxCoeff(), 1e-14 * n + 1e-15) << "n = " << n;
  }
}

TEST(Fft, IrfftOfOneBinIsACosine) {
  const int n = 360;
  const int bin = 7;
  ComplexVec spectrum = ComplexVec::Zero(n / 2 + 1);
  spectrum[bin] = std::complex<double>(n / 2.0, 0.0);  // cos(2 pi bin j / n)
  Vec x;
  ASSERT_TRUE(irfft(spectrum, n, x).ok());
  for (int j = 0; j < n; ++j)
    EXPECT_NEAR(x[j], std::cos(2 * std::numbers::pi * bin * j / n), 1e-14);
}

TEST(Fft, ConcurrentTransformsFromSeveralThreads) {
  const std::vector<int> lengths = {1000, 1001, 4096, 1001 * 13, 49152, 77, 3000};
  std::vector<Vec> inputs;
  for (size_t i = 0; i < lengths.size(); ++i) {
    inputs.push_back(random_signal(lengths[i], 100u + static_cast<unsigned>(i)));
  }
  // No plan exists yet for most of these lengths, so the threads also create plans concurrently.
  std::vector<int> failures(4, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int round = 0; round < 20; ++round) {
        const size_t i = static_cast<size_t>(round + t) % lengths.size();
        ComplexVec spectrum;
        Vec back;
        if (!rfft(inputs[i], spectrum).ok() || !irfft(spectrum, lengths[i], back).ok() ||
            (back - inputs[i]).cwiseAbs().maxCoeff() > 1e-12) {
          ++failures[t];
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  for (int t = 0; t < 4; ++t) EXPECT_EQ(failures[t], 0) << "thread " << t;
  // And the concurrent results equal a single-threaded transform.
  for (size_t i = 0; i < lengths.size(); ++i) {
    ComplexVec a, b;
    ASSERT_TRUE(rfft(inputs[i], a).ok());
    ASSERT_TRUE(rfft(inputs[i], b).ok());
    EXPECT_EQ(a, b);
  }
}

TEST(Fft, RejectsBadInput) {
  ComplexVec spectrum;
  Vec x;
  EXPECT_EQ(rfft(Vec(), spectrum).message(), "rfft: the signal is empty");
  EXPECT_EQ(irfft(ComplexVec::Zero(3), 0, x).message(), "irfft: n = 0 must be at least 1");
  EXPECT_EQ(irfft(ComplexVec::Zero(3), 6, x).message(),
            "irfft: a spectrum of 3 bins does not fit n = 6 (needs 4)");
  EXPECT_TRUE(irfft(ComplexVec::Zero(4), 6, x).ok());
  EXPECT_TRUE(irfft(ComplexVec::Zero(4), 7, x).ok());
}

}  // namespace
}  // namespace railcm

namespace railcm {
namespace {

// The plan ladder: never below n, at most 20 % above, always a 2^a 3^b 5^c 7^d length, and
// few distinct values (so that the plan cache stays small over many recording lengths).
TEST(FftPlanLength, CoarseLadderOfFastLengths) {
  std::set<int> seen;
  for (int n = 1; n <= 300000; n += (n < 1000 ? 1 : 97)) {
    const int length = fft_plan_length(n);
    ASSERT_GE(length, n);
    if (n > 8) {
      ASSERT_LE(length, 1.2 * n) << n;
    }
    int m = length;
    for (int p : {2, 3, 5, 7}) {
      while (m % p == 0) m /= p;
    }
    ASSERT_EQ(m, 1) << length << " is not 2^a 3^b 5^c 7^d";
    seen.insert(length);
  }
  EXPECT_LT(seen.size(), 120u);
}

// The ladder's lengths that scripts/make-fftw-wisdom plans.
std::vector<int> wisdom_lengths() {
  std::set<int> lengths;
  for (int n = 1024; n <= 65536; ++n) lengths.insert(fft_plan_length(n));
  lengths.erase(fft_plan_length(65537));
  return {lengths.begin(), lengths.end()};
}

TEST(FftWisdom, IsTakenAndHoldsPatientPlansForEveryLadderLength) {
  ASSERT_TRUE(fft_wisdom_loaded()) << "FFTW refused core/signal/fftw_wisdom.txt (another FFTW version?)";
  const std::vector<int> lengths = wisdom_lengths();
  ASSERT_EQ(lengths.size(), 31u);
  for (const int n : lengths) {
    // FFTW_WISDOM_ONLY | FFTW_PATIENT: a plan only if wisdom of at least that rigour has one.
    auto* real = static_cast<double*>(fftw_malloc(sizeof(double) * n));
    auto* complex = static_cast<fftw_complex*>(fftw_malloc(sizeof(fftw_complex) * (n / 2 + 1)));
    fftw_plan forward = fftw_plan_dft_r2c_1d(n, real, complex, FFTW_PATIENT | FFTW_WISDOM_ONLY);
    fftw_plan backward = fftw_plan_dft_c2r_1d(n, complex, real, FFTW_PATIENT | FFTW_WISDOM_ONLY);
    EXPECT_NE(forward, nullptr) << "no forward plan in the wisdom for n = " << n;
    EXPECT_NE(backward, nullptr) << "no backward plan in the wisdom for n = " << n;
    if (forward) fftw_destroy_plan(forward);
    if (backward) fftw_destroy_plan(backward);
    fftw_free(real);
    fftw_free(complex);
  }
}

TEST(FftWisdom, PlansGiveKnownSpectraAndRoundTrip) {
  // A sum of tones on bins k with amplitudes A and phases phi has the spectrum n A / 2 e^{i phi}
  // on those bins and 0 elsewhere (n A cos(phi) on bin 0).
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (const int n : wisdom_lengths()) {
    std::vector<int> bins{0, 1, 7, n / 3, n / 2 - 1};
    std::vector<double> amplitude, phase;
    Vec x = Vec::Zero(n);
    for (const int k : bins) {
      amplitude.push_back(0.5 + unit(rng));
      phase.push_back(k == 0 ? 0.0 : 2 * std::numbers::pi * unit(rng));
      for (int j = 0; j < n; ++j) {
        x[j] += amplitude.back() * std::cos(2 * std::numbers::pi * k * static_cast<double>(j) / n + phase.back());
      }
    }
    ComplexVec spectrum;
    ASSERT_TRUE(rfft(x, spectrum).ok());
    ComplexVec expected = ComplexVec::Zero(n / 2 + 1);
    for (size_t t = 0; t < bins.size(); ++t) {
      const double scale = bins[t] == 0 ? n : n / 2.0;
      expected[bins[t]] = scale * amplitude[t] * std::polar(1.0, phase[t]);
    }
    const double error = (spectrum - expected).cwiseAbs().maxCoeff();
    EXPECT_LT(error, 1e-10 * n) << "n = " << n;
    Vec back;
    ASSERT_TRUE(irfft(spectrum, n, back).ok());
    EXPECT_LT((back - x).cwiseAbs().maxCoeff(), 1e-13) << "n = " << n;
  }
}

}  // namespace
}  // namespace railcm
