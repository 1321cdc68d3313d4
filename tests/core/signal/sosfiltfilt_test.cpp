// sosfiltfilt's own properties, independent of SciPy: the initial conditions are the step's
// steady state, the padding rule, a pure tone's gain |H|^2 without delay, and errors.
#include "core/signal/sosfiltfilt.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "core/signal/butterworth.hpp"

namespace railcm {
namespace {

SosMatrix design(int order, BandType type, double f1, double f2 = 0.0, double fs = 2000.0) {
  SosMatrix sos;
  EXPECT_TRUE(butter_sos(order, type, f1, f2, fs, sos).ok());
  return sos;
}

double dc_gain(const SosMatrix& sos) {
  double g = 1.0;
  for (Eigen::Index s = 0; s < sos.rows(); ++s)
    g *= sos.row(s).head<3>().sum() / sos.row(s).tail<3>().sum();
  return g;
}

TEST(Sosfiltfilt, InitialConditionsAreTheStepSteadyState) {
  // Started from zi * c, a constant input c gives the constant output (DC gain) * c at once,
  // in each section and through the cascade.
  for (const SosMatrix& sos :
       {design(5, BandType::Lowpass, 40.0), design(4, BandType::Bandpass, 10.0, 300.0),
        design(3, BandType::Highpass, 5.0)}) {
    SosStates zi;
    ASSERT_TRUE(sosfilt_zi(sos, zi).ok());
    const double c = 2.5;
    Vec x = Vec::Constant(50, c);
    for (Eigen::Index s = 0; s < sos.rows(); ++s) {
      double z0 = zi(s, 0) * c, z1 = zi(s, 1) * c;
      Vec out(x.size());
      for (Eigen::Index i = 0; i < x.size(); ++i) {
        out[i] = sos(s, 0) * x[i] + z0;
        z0 = sos(s, 1) * x[i] - sos(s, 4) * out[i] + z1;
        z1 = sos(s, 2) * x[i] - sos(s, 5) * out[i];
      }
      const double expected = x[0] * sos.row(s).head<3>().sum() / sos.row(s).tail<3>().sum();
      EXPECT_NEAR((out.array() - expected).abs().maxCoeff(), 0.0,
                  1e-12 * (1.0 + std::fabs(expected)));
      x = out;
    }
    EXPECT_NEAR(x[0], c * dc_gain(sos), 1e-12);
  }
}

TEST(Sosfiltfilt, PaddingLengthFollowsSciPysRule) {
  // 3 * (2 sections + 1 - #first-order sections): first-order sections (b2 = a2 = 0) come from
  // odd low/high-pass orders only.
  for (int order = 1; order <= 12; ++order) {
    const int sections = (order + 1) / 2;
    const int first_order = order % 2;
    EXPECT_EQ(sosfiltfilt_padlen(design(order, BandType::Lowpass, 100.0)),
              3 * (2 * sections + 1 - first_order));
    EXPECT_EQ(sosfiltfilt_padlen(design(order, BandType::Highpass, 100.0)),
              3 * (2 * sections + 1 - first_order));
    EXPECT_EQ(sosfiltfilt_padlen(design(order, BandType::Bandpass, 50.0, 300.0)),
              3 * (2 * order + 1));
  }
}

TEST(Sosfiltfilt, ZeroPhaseToneGain) {
  const double fs = 2000.0;
  const SosMatrix sos = design(4, BandType::Lowpass, 100.0);
  // A tone well inside a long record comes out scaled by |H|^2, without delay.
  const int n = 8000;
  const double f = 110.0;
  Vec x(n);
  for (int i = 0; i < n; ++i) x[i] = std::sin(2 * std::numbers::pi * f * i / fs + 0.3);
  Vec y;
  ASSERT_TRUE(sosfiltfilt(sos, x, y).ok());
  const std::complex<double> zinv =
      std::exp(std::complex<double>(0.0, -2.0 * std::numbers::pi * f / fs));
  std::complex<double> h = 1.0;
  for (Eigen::Index s = 0; s < sos.rows(); ++s) {
    h *= (sos(s, 0) + zinv * (sos(s, 1) + zinv * sos(s, 2))) /
         (1.0 + zinv * (sos(s, 4) + zinv * sos(s, 5)));
  }
  const double gain = std::norm(h);
  double worst = 0.0;
  for (int i = 2000; i < n - 2000; ++i) worst = std::max(worst, std::fabs(y[i] - gain * x[i]));
  EXPECT_LT(worst, 1e-9) << "|H|^2 = " << gain;
}

TEST(Sosfiltfilt, OutputMayAliasInput) {
  const SosMatrix sos = design(3, BandType::Highpass, 20.0);
  Vec x = Vec::LinSpaced(200, -1.0, 4.0).array().sin();
  Vec expected;
  ASSERT_TRUE(sosfiltfilt(sos, x, expected).ok());
  ASSERT_TRUE(sosfiltfilt(sos, x, x).ok());
  EXPECT_EQ(x, expected);
}

TEST(Sosfiltfilt, RejectsBadInput) {
  const SosMatrix sos = design(4, BandType::Lowpass, 100.0);  // padlen 15
  Vec y;
  Status status = sosfiltfilt(sos, Vec::Ones(15), y);
  EXPECT_EQ(
      status.message(),
      "signal of 15 samples is too short for this filter: SciPy's padding needs more than 15");
  EXPECT_TRUE(sosfiltfilt(sos, Vec::Ones(16), y).ok());
  EXPECT_FALSE(sosfiltfilt(sos, Vec(), y).ok());

  EXPECT_EQ(sosfiltfilt(SosMatrix(), Vec::Ones(100), y).message(), "sos has no sections");
  SosMatrix unnormalised = sos;
  unnormalised(1, 3) = 2.0;
  EXPECT_EQ(sosfiltfilt(unnormalised, Vec::Ones(100), y).message(),
            "sos row 1 has a0 = 2; sections must be normalised to a0 = 1 (as SciPy requires)");
  SosMatrix integrator(1, 6);
  integrator << 1, 0, 0, 1, -1, 0;  // pole at z = 1
  EXPECT_EQ(sosfiltfilt(integrator, Vec::Ones(100), y).message(),
            "sos row 0 has a pole at z = 1, so it has no steady state for a step");
}

TEST(Sosfiltfilt, AfterRestEqualsTheWholeFilterBitForBit) {
  // A band-pass of order 4 (4 sections, padlen 27), a record with zeros ahead of it: the
  // outputs from the end of the zeros on are sosfiltfilt's, to the last bit, for stretches
  // of zeros shorter and longer than the padding.
  const SosMatrix sos = design(4, BandType::Bandpass, 2.0, 60.0, 500.0);
  const Eigen::Index data = 900;
  for (Eigen::Index rest : {0, 10, 27, 28, 400}) {
    Vec x = Vec::Zero(rest + data);
    for (Eigen::Index i = 0; i < data; ++i) {
      const double t = static_cast<double>(i) / 500.0;
      x[rest + i] = std::sin(2 * std::numbers::pi * 7.0 * t) * (1 - std::cos(2 * std::numbers::pi * t / 1.8)) + 0.1 * std::cos(97.0 * t * t);
    }
    Vec whole, after;
    ASSERT_TRUE(sosfiltfilt(sos, x, whole).ok());
    ASSERT_TRUE(sosfiltfilt_after_rest(sos, x, rest, after).ok()) << rest;
    ASSERT_EQ(after.size(), data) << rest;
    EXPECT_EQ(after, whole.segment(rest, data)) << "rest " << rest << ": largest difference "
                                                << (after - whole.segment(rest, data)).cwiseAbs().maxCoeff();
  }
}

TEST(Sosfiltfilt, AfterRestChecksTheRest) {
  const SosMatrix sos = design(2, BandType::Bandpass, 2.0, 60.0, 500.0);
  Vec x = Vec::Zero(300);
  x[40] = 0.5;
  Vec y;
  EXPECT_EQ(sosfiltfilt_after_rest(sos, x, 50, y).message(), "sample 40 of the 50 said to be at rest is 0.5, not 0");
  EXPECT_EQ(sosfiltfilt_after_rest(sos, x, 301, y).message(), "rest = 301 must lie in [0, 300]");
  EXPECT_EQ(sosfiltfilt_after_rest(sos, x, -1, y).message(), "rest = -1 must lie in [0, 300]");
  ASSERT_TRUE(sosfiltfilt_after_rest(sos, x, 40, y).ok());
  EXPECT_EQ(y.size(), 260);
}

}  // namespace
}  // namespace railcm
