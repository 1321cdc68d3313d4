// The multi-case objective: speed quantiles against a hand computation; objective^2 =
// |residual|^2 + spread; and an exact identity check: "measured" passages that are the very
// cases' simulations (same code, same resolution) give residual 0 at their parameters, and a
// larger objective at parameters away from them.
#include <gtest/gtest.h>

#include <cmath>

#include "core/calib/calibration_problem.hpp"

namespace railcm::calib {
namespace {

TEST(CalibrationProblem, SpeedQuantilesOfTheSample) {
  std::vector<double> q;
  ASSERT_TRUE(speed_quantiles({40, 44, 42, 46}, 1, q).ok());
  ASSERT_EQ(q.size(), 1u);
  EXPECT_DOUBLE_EQ(q[0], 43.0);  // the median of 40, 42, 44, 46
  // Quantiles 1/4 and 3/4, order statistic i at (i + 1/2) / 4: midway between the 1st and 2nd
  // and between the 3rd and 4th.
  ASSERT_TRUE(speed_quantiles({40, 44, 42, 46}, 2, q).ok());
  ASSERT_EQ(q.size(), 2u);
  EXPECT_DOUBLE_EQ(q[0], 41.0);
  EXPECT_DOUBLE_EQ(q[1], 45.0);
  ASSERT_TRUE(speed_quantiles({40, 44, 42, 46}, 4, q).ok());  // the sample itself
  EXPECT_EQ(q, (std::vector<double>{40, 42, 44, 46}));
  ASSERT_TRUE(speed_quantiles({44}, 3, q).ok());
  EXPECT_EQ(q, (std::vector<double>{44, 44, 44}));
  EXPECT_FALSE(speed_quantiles({}, 1, q).ok());
  const Status bad = speed_quantiles({44}, 0, q);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("speed count = 0"), std::string::npos) << bad.message();
}

// Two cases (two speeds over the parametric dip), coarse and short so that the test is quick.
struct CaseSetup {
  sim::SimParams base;
  SearchSpace space;
  std::vector<SimulationCase> cases;
  TrackParameters truth;
};

CaseSetup make_setup() {
  CaseSetup s;
  s.base.distance = kCalibrationDistance;
  s.base.time_step = kCalibrationTimeStep;
  s.base.element_length = kCalibrationElementLength;
  s.space = search_space_for(s.base.design);
  sim::SimExcitation excitation;
  EXPECT_TRUE(sim::make_dip_excitation(s.base, excitation).ok());
  for (const double v : {42.0, 46.0}) {
    SimulationCase c;
    c.label = "dip at " + std::to_string(v);
    c.speed = v;
    c.dip_position = s.base.dip_position;
    c.excitation = excitation;
    s.cases.push_back(c);
  }
  s.truth = s.space.start(s.base);
  s.truth.ballast_stiffness = 25e6;
  return s;
}

TEST(CalibrationProblem, CasesSimulatedAsMeasuredGiveZeroResidualAtTheirParameters) {
  const CaseSetup s = make_setup();
  // The "measured" passages: each case simulated at the truth, padded like a recording.
  std::vector<MeasuredPassage> passages;
  for (const SimulationCase& c : s.cases) {
    sim::SimParams p = s.base;
    p.speed = c.speed;
    p.dip_position = c.dip_position;
    apply_track_parameters(s.truth, s.space, p);
    sim::SimResult r;
    const Status run = sim::simulate(p, c.excitation, r);
    ASSERT_TRUE(run.ok()) << run.message();
    MeasuredPassage m;
    m.fs = p.output_rate;
    m.speed = c.speed;
    ASSERT_TRUE(padded_recording(p, r, kRestPadSeconds, m.accel, m.t_center).ok());
    passages.push_back(m);
  }
  CalibrationProblem problem;
  ASSERT_TRUE(make_calibration_problem(s.base, s.cases, s.space, passages, problem).ok());
  ASSERT_EQ(problem.measured.size(), 2u);
  EXPECT_GT(problem.measured_spread, 0);  // the two speeds differ

  TrackParameters wrong = s.truth;
  wrong.ballast_stiffness = 15e6;
  std::vector<Evaluation> e;
  ASSERT_TRUE(evaluate_batch(problem, std::vector<TrackParameters>{s.truth, wrong}, 2, e));
  ASSERT_EQ(e.size(), 2u);
  ASSERT_TRUE(e[0].error.empty()) << e[0].error;
  ASSERT_TRUE(e[1].error.empty()) << e[1].error;
  std::printf("[calibration problem] truth %.6f mm (floor %.6f mm), ballast 15 MN/m/m %.6f mm\n",
              e[0].objective * 1e3, std::sqrt(problem.measured_spread) * 1e3, e[1].objective * 1e3);
  EXPECT_LT(e[0].residual.norm(), 1e-12);
  EXPECT_NEAR(e[0].objective, std::sqrt(problem.measured_spread), 1e-15);
  EXPECT_GT(e[1].objective, e[0].objective + 0.02e-3);  // softer ballast: a deeper signature
  for (const Evaluation& x : e) {
    EXPECT_NEAR(x.objective * x.objective, x.residual.squaredNorm() + problem.measured_spread, 1e-18);
  }
  // One point, one thread, one case after the other: the same numbers.
  Evaluation serial;
  ASSERT_TRUE(evaluate_track_parameters(problem, wrong, serial).ok());
  EXPECT_DOUBLE_EQ(serial.objective, e[1].objective);
  // A stop poll that answers true ends the batch: nothing evaluated is returned.
  std::vector<Evaluation> stopped;
  EXPECT_FALSE(evaluate_batch(problem, std::vector<TrackParameters>{wrong}, 2, stopped, [] { return true; }));
  EXPECT_TRUE(stopped.empty());
}

TEST(CalibrationProblem, FailedCaseNamesItself) {
  CaseSetup s = make_setup();
  std::vector<MeasuredPassage> none;
  CalibrationProblem problem;
  const Status empty = make_calibration_problem(s.base, {}, s.space, {MeasuredPassage()}, problem);
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.message().find("no simulation case"), std::string::npos) << empty.message();
  const Status no_passage = make_calibration_problem(s.base, s.cases, s.space, none, problem);
  ASSERT_FALSE(no_passage.ok());
  EXPECT_NE(no_passage.message().find("no measured passage"), std::string::npos) << no_passage.message();
}

}  // namespace
}  // namespace railcm::calib
