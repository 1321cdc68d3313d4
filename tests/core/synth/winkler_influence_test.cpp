// The Winkler influence line against its closed forms: derivatives against finite
// differences, the foundation carrying the whole load, and the paper's magnitudes.
#include "fixtures/synth/winkler_influence.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace railcm::synth {
namespace {

TrackSupport support(const char* name) {
  TrackSupport s;
  EXPECT_TRUE(make_track_support(name, s).ok());
  return s;
}

class WinklerTest : public ::testing::TestWithParam<const char*> {};

TEST_P(WinklerTest, FirstDerivativeMatchesFiniteDifferences) {
  const TrackSupport s = support(GetParam());
  const double h = 1e-5;
  for (double xi : {-7.3, -2.0, -0.41, -1e-3, 1e-3, 0.37, 1.45, 2.9, 6.1}) {
    const double fd = (eta(s, xi + h) - eta(s, xi - h)) / (2 * h);
    EXPECT_NEAR(eta_d1(s, xi), fd, 1e-7 * s.w1 * s.beta) << "xi = " << xi;
  }
}

TEST_P(WinklerTest, SecondDerivativeMatchesFiniteDifferences) {
  const TrackSupport s = support(GetParam());
  const double h = 1e-4;
  for (double xi : {-7.3, -2.0, -0.41, -1e-2, 1e-2, 0.37, 1.45, 2.9, 6.1}) {
    const double fd2 = (eta(s, xi + h) - 2 * eta(s, xi) + eta(s, xi - h)) / (h * h);
    const double fd1 = (eta_d1(s, xi + h) - eta_d1(s, xi - h)) / (2 * h);
    const double scale = s.w1 * s.beta * s.beta;
    EXPECT_NEAR(eta_d2(s, xi), fd2, 1e-5 * scale) << "xi = " << xi;
    EXPECT_NEAR(eta_d2(s, xi), fd1, 1e-6 * scale) << "xi = " << xi;
  }
}

TEST_P(WinklerTest, SecondDerivativeIsContinuousAtTheLoad) {
  const TrackSupport s = support(GetParam());
  const double at0 = -2 * s.w1 * s.beta * s.beta;
  EXPECT_NEAR(eta_d2(s, 1e-9), at0, 1e-7 * std::abs(at0));
  EXPECT_NEAR(eta_d2(s, -1e-9), at0, 1e-7 * std::abs(at0));
  EXPECT_DOUBLE_EQ(eta(s, 0.0), s.w1);
  EXPECT_DOUBLE_EQ(eta_d1(s, 0.0), 0.0);
}

TEST_P(WinklerTest, CombinedEvaluationEqualsTheSeparateOnes) {
  const TrackSupport s = support(GetParam());
  for (double xi : {-3.3, -0.2, 0.0, 0.8, 5.0}) {
    double e0, e1, e2;
    eta_with_derivatives(s, xi, e0, e1, e2);
    EXPECT_DOUBLE_EQ(e0, eta(s, xi));
    EXPECT_DOUBLE_EQ(e1, eta_d1(s, xi));
    EXPECT_DOUBLE_EQ(e2, eta_d2(s, xi));
  }
}

// Beam on elastic foundation: k * integral of the rail deflection = F. The sleeper takes the
// pad/(pad+ballast) share of the rail deflection, and eta is per newton of axle (2 wheels).
TEST_P(WinklerTest, FoundationCarriesTheWholeLoad) {
  const TrackSupport s = support(GetParam());
  const double ballast_seat = s.ballast_stiffness * s.sleeper_half_length;
  const double share = s.pad_stiffness / (s.pad_stiffness + ballast_seat);
  const double expected = 0.5 * share / s.foundation_modulus;
  double integral = 0;
  const double dx = 1e-3;
  for (double x = -60; x <= 60; x += dx) integral += eta(s, x) * dx;
  EXPECT_NEAR(integral, expected, 1e-6 * expected);
}

TEST_P(WinklerTest, BetaAndDeflectionFollowFromThePaperTable4) {
  const TrackSupport s = support(GetParam());
  const double pad = std::string(GetParam()) == "stiff" ? 1200e6 : 60e6;  // Table 4
  const double ballast_seat = 20e6 * 1.3;
  const double seat = pad * ballast_seat / (pad + ballast_seat);
  const double k = seat / 0.6;
  const double EI = 3 * 210e9 * 3055e-8;
  const double beta = std::pow(k / (4 * EI), 0.25);
  EXPECT_NEAR(s.beta, beta, 1e-12 * beta);
  const double wheel = 15.5e3 * 9.80665 / 2;
  const double rail_deflection = wheel * beta / (2 * k);  // Hetényi: w0 = F*beta/(2k)
  EXPECT_NEAR(15.5e3 * 9.80665 * s.w1, rail_deflection * pad / (pad + ballast_seat), 1e-12);
}

// Paper section 5 / Fig 15: sleeper displacements of 0.65-1.25 mm; the brief asks 0.5-1.3 mm
// for the quasi-static peak under a 15.5 t bogie (axles 2.9 m apart).
TEST_P(WinklerTest, BogiePeakIsOfThePapersMagnitude) {
  const TrackSupport s = support(GetParam());
  const double P = 15.5e3 * 9.80665;
  double peak = 0;
  for (double x = -4; x <= 4; x += 1e-3) peak = std::max(peak, P * (eta(s, x - 1.45) + eta(s, x + 1.45)));
  EXPECT_GE(peak, 0.5e-3);
  EXPECT_LE(peak, 1.3e-3);
}

TEST_P(WinklerTest, CutoffLeavesNegligibleTail) {
  const TrackSupport s = support(GetParam());
  const double L = influence_cutoff_distance(s);
  EXPECT_LT(std::abs(eta(s, L)), 1e-15 * s.w1 * 1.5);
  EXPECT_LT(std::abs(eta_d2(s, L)), 1e-15 * 2 * s.w1 * s.beta * s.beta * 1.5);
}

INSTANTIATE_TEST_SUITE_P(Supports, WinklerTest, ::testing::Values("stiff", "soft"));

TEST(Winkler, SoftSupportHasTheLongerInfluenceLine) {
  const TrackSupport stiff = support("stiff");
  const TrackSupport soft = support("soft");
  EXPECT_LT(soft.beta, stiff.beta);
}

TEST(Winkler, UnknownSupportIsAnError) {
  TrackSupport s;
  const Status st = make_track_support("ballastless", s);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("support"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("ballastless"), std::string::npos) << st.message();
}

}  // namespace
}  // namespace railcm::synth
