// The Timoshenko element against closed-form beam theory.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>

#include "core/sim/timoshenko_beam.hpp"
#include "core/sim/track_model.hpp"

namespace railcm::sim {
namespace {

// Lowest natural frequency (Hz) of a simply supported Timoshenko beam: the smaller root of
// EI k^4 - rhoA w^2 - (rhoI + EI rhoA / kGA) k^2 w^2 + (rhoI rhoA / kGA) w^4 = 0, k = pi / L.
double timoshenko_pinned_frequency(const BeamSection& s, double length) {
  const double k = std::numbers::pi / length;
  const double a = s.rhoI * s.rhoA / s.kGA;
  const double b = -(s.rhoA + (s.rhoI + s.EI * s.rhoA / s.kGA) * k * k);
  const double c = s.EI * k * k * k * k;
  const double w2 = (-b - std::sqrt(b * b - 4 * a * c)) / (2 * a);
  return std::sqrt(w2) / (2 * std::numbers::pi);
}

double fe_pinned_frequency(const BeamSection& s, double length, int elements) {
  const int n = 2 * (elements + 1);
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(n, n), m = Eigen::MatrixXd::Zero(n, n);
  const double h = length / elements;
  for (int e = 0; e < elements; ++e) {
    k.block<4, 4>(2 * e, 2 * e) += beam_stiffness(s, h);
    m.block<4, 4>(2 * e, 2 * e) += beam_mass(s, h);
  }
  // Pinned ends: remove w at both ends.
  std::vector<int> keep;
  for (int i = 0; i < n; ++i)
    if (i != 0 && i != n - 2) keep.push_back(i);
  Eigen::MatrixXd kr(keep.size(), keep.size()), mr(keep.size(), keep.size());
  for (size_t i = 0; i < keep.size(); ++i)
    for (size_t j = 0; j < keep.size(); ++j) kr(i, j) = k(keep[i], keep[j]), mr(i, j) = m(keep[i], keep[j]);
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(kr, mr);
  return std::sqrt(es.eigenvalues()[0]) / (2 * std::numbers::pi);
}

TEST(TimoshenkoBeam, PinnedPinnedFrequencyOfA60E1SpanMatchesTimoshenkoTheory) {
  const BeamSection rail = rail_60e1_section();
  const double exact = timoshenko_pinned_frequency(rail, 0.6);
  const double euler = std::numbers::pi / (2 * 0.36) * std::sqrt(rail.EI / rail.rhoA);
  // The element converges to the exact value from above, the error falling about 4x per halving.
  double previous_error = 1;
  for (int elements : {2, 4, 8, 16, 32}) {
    const double fe = fe_pinned_frequency(rail, 0.6, elements);
    const double error = fe / exact - 1;
    EXPECT_GT(error, -1e-9) << elements << " elements: FE " << fe << " Hz below Timoshenko " << exact << " Hz";
    EXPECT_LT(error, previous_error / 3) << elements << " elements: FE " << fe << " Hz, Timoshenko " << exact << " Hz";
    previous_error = error;
  }
  EXPECT_LT(previous_error, 1e-3) << "32 elements still " << previous_error << " above";
  // Shear and rotary inertia bring the Euler-Bernoulli estimate down.
  EXPECT_LT(exact, 0.85 * euler) << "Timoshenko " << exact << " Hz vs Euler-Bernoulli " << euler << " Hz";
}

TEST(TimoshenkoBeam, CantileverTipDeflectionIsExactWithOneElement) {
  const BeamSection s = rail_60e1_section();
  const double length = 0.5, load = 1000;
  const Mat4 k = beam_stiffness(s, length);
  const Eigen::Matrix2d kf = k.block<2, 2>(2, 2);  // node 1 clamped
  const Eigen::Vector2d x = kf.inverse() * Eigen::Vector2d(load, 0);
  const double exact = load * std::pow(length, 3) / (3 * s.EI) + load * length / s.kGA;
  EXPECT_NEAR(x[0] / exact, 1.0, 1e-10) << "FE " << x[0] << " m, exact " << exact << " m";
}

TEST(TimoshenkoBeam, ClampedMidpointComplianceMatchesClosedForm) {
  const BeamSection s = rail_60e1_section();
  const double length = 0.3;
  const double exact = std::pow(length, 3) / (192 * s.EI) + length / (4 * s.kGA);
  const double c = clamped_point_compliance(s, length, 0.5);
  EXPECT_NEAR(c / exact, 1.0, 1e-9) << "compliance " << c << " m/N, closed form " << exact << " m/N";
  EXPECT_EQ(clamped_point_compliance(s, length, 0.0), 0.0);
  EXPECT_EQ(clamped_point_compliance(s, length, 1.0), 0.0);
}

TEST(TimoshenkoBeam, ShapeFunctionsInterpolateNodesAndRigidMotion) {
  const BeamSection s = rail_60e1_section();
  const double length = 0.3;
  const Vec4 n0 = beam_shape(s, length, 0.0), n1 = beam_shape(s, length, 1.0);
  EXPECT_NEAR(n0[0], 1, 1e-14);
  EXPECT_NEAR(n0[2], 0, 1e-14);
  EXPECT_NEAR(n1[2], 1, 1e-14);
  EXPECT_NEAR(n1[0], 0, 1e-14);
  for (double xi : {0.1, 0.37, 0.8}) {
    const Vec4 n = beam_shape(s, length, xi);
    EXPECT_NEAR(n[0] + n[2], 1.0, 1e-14) << "translation at xi = " << xi;
    // Rigid rotation by 1 rad about node 1: w = a, theta = 1 at both nodes.
    EXPECT_NEAR(n[1] + n[2] * length + n[3], xi * length, 1e-14) << "rotation at xi = " << xi;
  }
}

}  // namespace
}  // namespace railcm::sim
