// Parameters: defaults, the JSON-facing setter and its errors, and the run limits.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/sim/simulator.hpp"

namespace railcm::sim {
namespace {

TEST(SimParams, DefaultsAreThePapersNominalModelAndValidate) {
  const SimParams p;
  EXPECT_TRUE(p.validate().ok()) << p.validate().message();
  EXPECT_DOUBLE_EQ(p.speed, 160 / 3.6);
  EXPECT_DOUBLE_EQ(p.pad_stiffness_value(), 1200e6);
  EXPECT_DOUBLE_EQ(p.pad_damping_value(), 25e3);
  EXPECT_DOUBLE_EQ(p.ballast_stiffness, 30e6);
  EXPECT_DOUBLE_EQ(p.ballast_damping, 125e3);
  EXPECT_EQ(p.n_sleepers, 37);
  EXPECT_DOUBLE_EQ(p.vehicle.wheelset_mass, 1340);
  EXPECT_DOUBLE_EQ(p.vehicle.axle_load, 15500);
  EXPECT_DOUBLE_EQ(p.vehicle.wheel_radius, 0.46);
  EXPECT_DOUBLE_EQ(p.vehicle.axle_spacing, 2.9);
  EXPECT_LE(p.element_length, 0.3);
  EXPECT_DOUBLE_EQ(p.distance, 10);
  EXPECT_DOUBLE_EQ(p.output_rate, 2000);
}

TEST(SimParams, DesignSetsThePadUnlessThePadIsGiven) {
  SimParams p;
  ASSERT_TRUE(set_param(p, "design", "EV-60E").ok());
  EXPECT_DOUBLE_EQ(p.pad_stiffness_value(), 60e6);
  EXPECT_DOUBLE_EQ(p.pad_damping_value(), 6e3);
  ASSERT_TRUE(set_param(p, "pad_stiffness", 80e6).ok());
  EXPECT_DOUBLE_EQ(p.pad_stiffness_value(), 80e6);
}

TEST(SimParams, EveryKeyIsAccepted) {
  for (const std::string& key : sim_param_keys()) {
    SimParams p;
    Status s = set_param(p, key, 1.0);
    if (!s.ok() && s.message().find("expects text") != std::string::npos) continue;  // text keys
    if (!s.ok()) {
      // Numeric keys whose range excludes 1.0 still must name the key.
      EXPECT_NE(s.message().find(key), std::string::npos) << key << ": " << s.message();
    }
  }
  SimParams p;
  EXPECT_TRUE(set_param(p, "voided_sleepers", 3.0).ok());
  EXPECT_EQ(p.voided_sleepers, 3);
  EXPECT_TRUE(set_param(p, "track", "plain").ok());
  EXPECT_EQ(p.track, "plain");
}

TEST(SimParams, ErrorsNameTheKeyAndTheValue) {
  SimParams p;
  struct Case {
    const char* key;
    double value;
    const char* expect;
  };
  const Case cases[] = {
      {"speed", -3, "speed = -3"},
      {"ballast_stiffness", 0, "ballast_stiffness = 0"},
      {"voided_sleepers", 5, "voided_sleepers = 5"},
      {"voided_sleepers", 2.5, "voided_sleepers = 2.5"},
      {"n_sleepers", 3, "n_sleepers = 3"},
      {"element_length", 0.5, "element_length = 0.5"},
      {"time_step", NAN, "time_step = nan"},
      {"rail_bending_factor", -1, "rail_bending_factor = -1"},
      {"hht_alpha", 0.2, "hht_alpha = 0.2"},
  };
  for (const Case& c : cases) {
    const Status s = set_param(p, c.key, c.value);
    ASSERT_FALSE(s.ok()) << c.key;
    EXPECT_NE(s.message().find(c.expect), std::string::npos) << s.message();
  }
  Status s = set_param(p, "no_such_key", 1.0);
  EXPECT_NE(s.message().find("no_such_key"), std::string::npos) << s.message();
  s = set_param(p, "design", "UIC54");
  EXPECT_NE(s.message().find("design = 'UIC54'"), std::string::npos) << s.message();
  s = set_param(p, "design", 3.0);
  EXPECT_NE(s.message().find("design expects text"), std::string::npos) << s.message();
  s = set_param(p, "speed", "fast");
  EXPECT_NE(s.message().find("speed expects a number"), std::string::npos) << s.message();
  // Cross-field checks in validate().
  SimParams q;
  q.dip_blend = 0.8;
  s = q.validate();
  EXPECT_NE(s.message().find("dip_blend = 0.8"), std::string::npos) << s.message();
  q = SimParams();
  q.output_rate = 1000;
  q.antialias_cutoff = 600;
  s = q.validate();
  EXPECT_NE(s.message().find("antialias_cutoff = 600"), std::string::npos) << s.message();
}

TEST(SimParams, RunLimitsStopARunWithAnError) {
  SimParams p;
  p.limits.max_steps = 1000;
  SimResult r;
  Status s = simulate(p, r);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("max_steps = 1000"), std::string::npos) << s.message();
  // A speed that validates (> 0) but needs more steps than an int holds: the same error, not an
  // overflowing cast (-fsanitize=float-cast-overflow under scripts/test).
  p = SimParams();
  ASSERT_TRUE(set_param(p, "speed", 1e-300).ok());
  s = simulate(p, r);
  EXPECT_NE(s.message().find("time steps, above max_steps"), std::string::npos) << s.message();
  p = SimParams();
  p.limits.max_dofs = 500;
  s = simulate(p, r);
  EXPECT_NE(s.message().find("max_dofs = 500"), std::string::npos) << s.message();
  p = SimParams();
  p.limits.max_seconds = 1e-6;
  s = simulate(p, r);
  EXPECT_NE(s.message().find("max_seconds"), std::string::npos) << s.message();
}

// Every number key at values from 1e-300 to 1e300 (those that validate): the model is built and
// the run is refused or started, never an overflowing cast or an out-of-range index on the way
// (checked under the sanitizers by scripts/test). max_steps = 1 stops each run before its first
// step, so that the whole sweep takes a fraction of a second.
TEST(SimParams, ExtremeAcceptedValuesAreRefusedOrRunNeverUndefined) {
  const double values[] = {1e-300, 1e-30, 1e-9, 1e-3, 0.5, 1, 3, 1e3, 1e6, 1e9, 1e30, 1e300, -1e-300, -1, -1e300};
  int accepted = 0, refused = 0;
  for (const std::string& key : sim_param_keys()) {
    for (const double v : values) {
      SimParams p;
      if (!set_param(p, key, v).ok()) continue;
      if (key != "max_steps") p.limits.max_steps = 1;
      if (key != "max_seconds") p.limits.max_seconds = 5;
      SimResult r;
      const Status s = simulate(p, r);
      (s.ok() ? accepted : refused) += 1;
      if (!s.ok()) {
        EXPECT_FALSE(s.message().empty()) << key << " = " << v;
      }
    }
  }
  EXPECT_GT(refused, 50);
  std::printf("extreme simulator parameters: %d runs refused, %d ran\n", refused, accepted);
}

TEST(SimParams, TheRunMustStartAndEndTwoMetresFromTheExcitation) {
  SimParams p;
  p.distance = 6;  // the leading wheel would start 1.05 m before the dip
  SimResult r;
  const Status s = simulate(p, r);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("at least 2 m before"), std::string::npos) << s.message();
  p.distance = 30;  // beyond the modelled track
  EXPECT_NE(simulate(p, r).message().find("ends of the modelled track"), std::string::npos);
}

TEST(SimParams, ABadTrajectoryIsAnError) {
  SimParams p;
  SimExcitation e;
  e.wheel[1][0].x = {0.0, 1.0, 0.5};
  e.wheel[1][0].z = {0.0, 0.0, 0.0};
  SimResult r;
  const Status s = simulate(p, e, r);
  EXPECT_NE(s.message().find("trailing wheelset, crossing rail: x must increase"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace railcm::sim
