// The degradation schedule: linear between points, steps where two points share a day, the
// catalogue value for crossings it does not name, errors that name line and column; and a plan
// takes each passage's degradation from it at the passage's start.
#include <gtest/gtest.h>

#include "fixtures/synth/degradation_schedule.hpp"

namespace railcm::synth {
namespace {

const char* kSchedule =
    "crossing_id,day,degradation,intervention\n"
    "A,0,0.2,\n"
    "A,10,0.2,\n"
    "A,30,0.6,\n"
    "A,30,0.1,welding\n";

TEST(DegradationSchedule, LinearBetweenPointsAndAStepAtTheRepair) {
  std::vector<DegradationPoint> points;
  ASSERT_TRUE(parse_degradation_schedule(kSchedule, "s.csv", points).ok());
  ASSERT_EQ(points.size(), 4u);
  EXPECT_EQ(points[3].intervention, "welding");
  EXPECT_DOUBLE_EQ(scheduled_degradation(points, "A", -5, 9), 0.2);   // before the first point
  EXPECT_DOUBLE_EQ(scheduled_degradation(points, "A", 5, 9), 0.2);
  EXPECT_DOUBLE_EQ(scheduled_degradation(points, "A", 20, 9), 0.4);   // halfway from 0.2 to 0.6
  EXPECT_NEAR(scheduled_degradation(points, "A", 29.999, 9), 0.6, 1e-4);
  EXPECT_DOUBLE_EQ(scheduled_degradation(points, "A", 30, 9), 0.1);   // the repair holds from its instant
  EXPECT_DOUBLE_EQ(scheduled_degradation(points, "A", 80, 9), 0.1);
  EXPECT_DOUBLE_EQ(scheduled_degradation(points, "B", 20, 0.7), 0.7);  // not in the schedule
}

TEST(DegradationSchedule, ErrorsNameLineAndColumn) {
  std::vector<DegradationPoint> points;
  auto st = parse_degradation_schedule("crossing_id,day,degradation\n", "s.csv", points);
  EXPECT_NE(st.message().find("s.csv:1: header"), std::string::npos) << st.message();
  st = parse_degradation_schedule("crossing_id,day,degradation,intervention\nA,x,0.2,\n", "s.csv", points);
  EXPECT_NE(st.message().find("s.csv:2: day = 'x'"), std::string::npos) << st.message();
  st = parse_degradation_schedule("crossing_id,day,degradation,intervention\nA,1,-0.2,\n", "s.csv", points);
  EXPECT_NE(st.message().find("s.csv:2: degradation = '-0.2'"), std::string::npos) << st.message();
  st = parse_degradation_schedule("crossing_id,day,degradation,intervention\nA,1,0.2,polish\n", "s.csv", points);
  EXPECT_NE(st.message().find("intervention = 'polish'"), std::string::npos) << st.message();
  st = parse_degradation_schedule("crossing_id,day,degradation,intervention\nA,5,0.2,\nA,4,0.3,\n", "s.csv", points);
  EXPECT_NE(st.message().find("s.csv:3: day = 4 is before"), std::string::npos) << st.message();
}

TEST(DegradationSchedule, PlanTakesTheDegradationAtEachStart) {
  std::vector<CrossingFixture> crossings(2);
  crossings[0].crossing_id = "A";
  crossings[0].degradation = 0.9;
  crossings[1].crossing_id = "B";
  crossings[1].degradation = 0.3;
  for (auto& c : crossings) {
    c.direction = "facing";
    c.support = "stiff";
    c.line_speed_mps = 44.4;
    c.fs_hz = 2000;
    c.sensor_range_g = 50;
    c.sensor_offset_m = 0.5;
  }
  std::vector<PlannedPassage> plan;
  ASSERT_TRUE(plan_passages(crossings, 50, 3, 60, plan).ok());
  std::vector<DegradationPoint> points;
  ASSERT_TRUE(parse_degradation_schedule(kSchedule, "s.csv", points).ok());
  ASSERT_TRUE(apply_degradation_schedule(crossings, points, plan).ok());
  int checked = 0;
  for (const auto& p : plan) {
    const double day = (p.t_start - kPlanEpoch) / 86400.0;
    if (p.crossing == 1) {
      EXPECT_DOUBLE_EQ(p.spec.degradation, 0.3);
      continue;
    }
    const double expected = day < 10 ? 0.2 : (day < 30 ? 0.2 + 0.4 * (day - 10) / 20 : 0.1);
    EXPECT_NEAR(p.spec.degradation, expected, 1e-12) << "day " << day;
    ++checked;
  }
  EXPECT_EQ(checked, 50);
  points.push_back({"Z", 1, 0.5, ""});
  EXPECT_NE(apply_degradation_schedule(crossings, points, plan).message().find("'Z'"), std::string::npos);
}

}  // namespace
}  // namespace railcm::synth
