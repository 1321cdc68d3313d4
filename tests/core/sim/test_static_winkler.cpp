// Static check: rail deflection under a wheelset's static wheel loads on plain track against
// the continuous Winkler beam, w0 = F beta / (2k), k = pad and ballast in series per sleeper
// spacing (ballast under a rail seat: half the sleeper length).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/sim/static_track.hpp"

namespace railcm::sim {
namespace {

double foundation_modulus(const SimParams& p) {
  const double ballast_per_seat = p.ballast_stiffness * kPlainSleeperLength / 2;
  const double seat = 1 / (1 / p.pad_stiffness_value() + 1 / ballast_per_seat);
  return seat / p.sleeper_spacing;
}

// Infinite Euler-Bernoulli beam on a Winkler foundation (Hetényi).
double winkler_euler(double force, double ei, double k) {
  const double beta = std::pow(k / (4 * ei), 0.25);
  return force * beta / (2 * k);
}

// Infinite Timoshenko beam on a Winkler foundation, load-point deflection by Fourier
// integral: W(q) = F (EI q^2 + kGA) / (k (EI q^2 + kGA) + kGA EI q^4), w0 = (1/pi) int_0^inf W.
double winkler_timoshenko(double force, double ei, double kga, double k) {
  const double q0 = std::pow(k / ei, 0.25);
  const int n = 200000;  // q = q0 tan(theta), Simpson in theta over [0, pi/2)
  double sum = 0;
  const double h = (std::numbers::pi / 2) / n;
  for (int i = 0; i <= n; ++i) {
    const double th = std::min(i * h, std::numbers::pi / 2 - 1e-12);
    const double q = q0 * std::tan(th), dq = q0 / (std::cos(th) * std::cos(th));
    const double w = force * (ei * q * q + kga) / (k * (ei * q * q + kga) + kga * ei * q * q * q * q);
    const double weight = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
    sum += weight * w * dq;
  }
  return sum * h / 3 / std::numbers::pi;
}

struct Deflections {
  double above_sleeper = 0, mid_span = 0;
};

Deflections model_deflection(const SimParams& p) {
  StaticTrack st;
  EXPECT_TRUE(st.init(p).ok());
  const double f = p.static_wheel_load();
  const double xs = st.model().sleeper_x[st.model().sensor_sleeper];
  Deflections d;
  for (int at_mid = 0; at_mid < 2; ++at_mid) {
    const double x = xs + at_mid * p.sleeper_spacing / 2;
    Vec u;
    EXPECT_TRUE(st.solve({{0, x, f}, {1, x, f}}, u).ok());
    (at_mid ? d.mid_span : d.above_sleeper) = -st.rail_deflection(u, 0, x, f);
  }
  return d;
}

SimParams plain_track(const char* design) {
  SimParams p;
  p.track = "plain";
  p.design = design;
  return p;
}

TEST(StaticWinkler, EulerBernoulliRailOnRigidSleepersMatchesWinklerWithin5Percent) {
  for (const char* design : {"UIC60", "EV-60E"}) {
    SimParams p = plain_track(design);
    p.rail_beam = "euler-bernoulli";
    p.sleeper_model = "rigid";
    const double w0 = winkler_euler(p.static_wheel_load(), rail_60e1_section().EI, foundation_modulus(p));
    const Deflections d = model_deflection(p);
    std::printf("[winkler] %s EB rail, rigid sleepers: w0 = %.4f mm, model %.4f mm above sleeper (%+.2f%%), "
                "%.4f mm mid-span (%+.2f%%)\n", design, w0 * 1e3, d.above_sleeper * 1e3,
                100 * (d.above_sleeper / w0 - 1), d.mid_span * 1e3, 100 * (d.mid_span / w0 - 1));
    EXPECT_NEAR(d.above_sleeper / w0, 1.0, 0.05) << design << ": model " << d.above_sleeper << " m, Winkler " << w0;
    EXPECT_NEAR(d.mid_span / w0, 1.0, 0.05) << design << ": model " << d.mid_span << " m, Winkler " << w0;
  }
}

TEST(StaticWinkler, TimoshenkoRailOnRigidSleepersMatchesTimoshenkoWinklerWithin5Percent) {
  for (const char* design : {"UIC60", "EV-60E"}) {
    SimParams p = plain_track(design);
    p.sleeper_model = "rigid";
    const BeamSection rail = rail_60e1_section();
    const double k = foundation_modulus(p);
    const double w0 = winkler_timoshenko(p.static_wheel_load(), rail.EI, rail.kGA, k);
    const double w_eb = winkler_euler(p.static_wheel_load(), rail.EI, k);
    const Deflections d = model_deflection(p);
    std::printf("[winkler] %s Timoshenko rail, rigid sleepers: Timoshenko-Winkler %.4f mm (EB %.4f mm), model "
                "%.4f mm above sleeper (%+.2f%%), %.4f mm mid-span (%+.2f%%)\n", design, w0 * 1e3, w_eb * 1e3,
                d.above_sleeper * 1e3, 100 * (d.above_sleeper / w0 - 1), d.mid_span * 1e3, 100 * (d.mid_span / w0 - 1));
    EXPECT_NEAR(d.above_sleeper / w0, 1.0, 0.05) << design;
    EXPECT_NEAR(d.mid_span / w0, 1.0, 0.05) << design;
  }
}

TEST(StaticWinkler, FlexibleBearersAddTheirBendingToTheDeflection) {
  // The default model: Timoshenko rail on bending bearers. The bearers' bending makes a rail
  // seat softer than half the sleeper's ballast; report the figure against plain Winkler.
  SimParams p = plain_track("UIC60");
  SimParams rigid = p;
  rigid.sleeper_model = "rigid";
  const double w0 = winkler_euler(p.static_wheel_load(), rail_60e1_section().EI, foundation_modulus(p));
  const Deflections d = model_deflection(p), dr = model_deflection(rigid);
  std::printf("[winkler] UIC60 default model: %.4f mm above sleeper (%+.2f%% vs EB Winkler), %.4f mm mid-span "
              "(%+.2f%%); rigid sleepers %.4f / %.4f mm\n", d.above_sleeper * 1e3, 100 * (d.above_sleeper / w0 - 1),
              d.mid_span * 1e3, 100 * (d.mid_span / w0 - 1), dr.above_sleeper * 1e3, dr.mid_span * 1e3);
  EXPECT_GT(d.above_sleeper, dr.above_sleeper);
  EXPECT_LT(d.above_sleeper / dr.above_sleeper, 1.10);
}

}  // namespace
}  // namespace railcm::sim
