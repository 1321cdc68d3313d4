// params_json / apply_params_json round trip and the run input hash.
#include <gtest/gtest.h>

#include "core/calib/params_text.hpp"
#include "core/sim/simulator.hpp"

namespace railcm::calib {
namespace {

TEST(ParamsText, DefaultsGiveAnEmptyDiffAndEveryKeyInTheFullText) {
  const sim::SimParams defaults;
  EXPECT_EQ(params_json(defaults, true), "{}");
  const std::string full = params_json(defaults, false);
  for (const std::string& key : sim::sim_param_keys()) {
    // Keys whose default is "not set" (derived) are left out.
    if (key == "pad_stiffness" || key == "pad_damping" || key == "void_center" || key == "antialias_cutoff") continue;
    EXPECT_NE(full.find("\"" + key + "\":"), std::string::npos) << key << " missing from " << full;
  }
}

TEST(ParamsText, RoundTripReproducesEveryChangedField) {
  sim::SimParams p;
  p.speed = 52.7778;
  p.design = "EV-60E";
  p.move = "trailing";
  p.ballast_stiffness = 12.345678901234e6;
  p.voided_sleepers = 3;
  p.void_depth = 0.00111;
  p.pad_stiffness = 61e6;
  p.vehicle.axle_load = 16000;
  p.limits.max_seconds = 30;
  const std::string text = params_json(p, true);
  sim::SimParams q;
  ASSERT_TRUE(apply_params_json(text, q).ok()) << text;
  EXPECT_EQ(params_json(q, false), params_json(p, false)) << text;
  EXPECT_EQ(q.ballast_stiffness, p.ballast_stiffness);  // exact: shortest round-trip numbers
  EXPECT_EQ(q.voided_sleepers, 3);
  EXPECT_EQ(q.design, "EV-60E");
}

TEST(ParamsText, BadKeyIsNamed) {
  sim::SimParams p;
  const Status s = apply_params_json("{\"ballast_stifness\": 1}", p);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("ballast_stifness"), std::string::npos) << s.message();
}

TEST(ParamsText, HashChangesWithParametersExcitationAndLabel) {
  sim::SimParams p;
  sim::SimExcitation e;
  ASSERT_TRUE(sim::make_dip_excitation(p, e).ok());
  const std::string h = run_input_hash(p, e, "S1002");
  EXPECT_EQ(h.size(), 16u);
  EXPECT_EQ(h, run_input_hash(p, e, "S1002"));
  EXPECT_NE(h, run_input_hash(p, e, "WORN01"));
  sim::SimParams q = p;
  q.ballast_damping *= 1 + 1e-12;
  EXPECT_NE(h, run_input_hash(q, e, "S1002"));
  sim::SimExcitation f = e;
  f.wheel[0][0].z[f.wheel[0][0].z.size() / 2] += 1e-9;
  EXPECT_NE(h, run_input_hash(p, f, "S1002"));
  // Known FNV-1a 64 values (the published test vectors).
  EXPECT_EQ(fnv1a_hex(""), "cbf29ce484222325");
  EXPECT_EQ(fnv1a_hex("a"), "af63dc4c8601ec8c");
}

}  // namespace
}  // namespace railcm::calib
