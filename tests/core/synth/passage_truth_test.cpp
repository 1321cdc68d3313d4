// The passage truth against geometry written out here from the published X2 data (not from the
// library): axle times, bogie list, neighbour distances, the cabin-car bogie, partial
// recordings, the mean speed.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "fixtures/synth/passage_synth.hpp"

namespace railcm::synth {
namespace {

struct Car { double length, centres; bool power, cabin; };

// Published X2 data: power car 17.75 m / 8.975 m, coaches and cabin car 24.95 m / 17.7 m, 2.9 m bogies.
std::vector<Car> x2_cars(int coaches, bool power_leading) {
  std::vector<Car> cars;
  const Car power{17.75, 8.975, true, false}, coach{24.95, 17.7, false, false},
      cabin{24.95, 17.7, false, true};
  cars.push_back(power_leading ? power : cabin);
  for (int i = 0; i < coaches; ++i) cars.push_back(coach);
  cars.push_back(power_leading ? cabin : power);
  return cars;
}

std::vector<double> bogie_offsets(const std::vector<Car>& cars) {
  std::vector<double> out;
  double front = 0;
  for (const Car& c : cars) {
    out.push_back(front + (c.length - c.centres) / 2);
    out.push_back(front + (c.length + c.centres) / 2);
    front += c.length;
  }
  return out;
}

PassageSpec quiet_spec() {
  PassageSpec s;
  s.degradation = 0;
  return s;
}

TEST(PassageTruth, AxleTimesMatchGeometryAndSpeed) {
  PassageSpec spec = quiet_spec();
  spec.speed = 50.0;
  Passage p;
  ASSERT_TRUE(synthesize(spec, p).ok());
  const auto bogies = bogie_offsets(x2_cars(5, true));
  ASSERT_EQ(p.axle_times.size(), 2 * bogies.size());
  const double first = bogies[0] - 1.45;
  for (size_t b = 0; b < bogies.size(); ++b) {
    for (int a = 0; a < 2; ++a) {
      const double offset = bogies[b] + (a == 0 ? -1.45 : 1.45);
      EXPECT_NEAR(p.axle_times[2 * b + a], spec.lead_in + (offset - first) / spec.speed, 1e-9)
          << "bogie " << b << " axle " << a;
    }
    EXPECT_NEAR(p.bogies[b].t_center, spec.lead_in + (bogies[b] - first) / spec.speed, 1e-9);
    EXPECT_NEAR(p.bogies[b].t1 - p.bogies[b].t0, 10.0 / spec.speed, 1e-9);
  }
  EXPECT_NEAR(p.mean_speed, 50.0, 1e-12);
  // The recording: lead_in before the first axle, lead_out after the last.
  const double last = bogies.back() + 1.45;
  EXPECT_NEAR((p.accel.size() - 1) / spec.fs, spec.lead_in + (last - first) / spec.speed + spec.lead_out,
              1.0 / spec.fs);
}

TEST(PassageTruth, DriftKeepsTheMeanSpeedAndChangesTheSpeedByTheDrift) {
  PassageSpec spec = quiet_spec();
  spec.speed = 40.0;
  spec.speed_drift = 0.02;
  Passage p;
  ASSERT_TRUE(synthesize(spec, p).ok());
  const auto bogies = bogie_offsets(x2_cars(5, true));
  const double span = bogies.back() - bogies.front() + 2.9;
  const double T = p.axle_times.back() - p.axle_times.front();
  EXPECT_NEAR(span / T, 40.0, 1e-9) << "mean of v over the axle interval";
  EXPECT_NEAR(p.mean_speed, 40.0, 1e-9);
  // With v rising linearly, the first bogie's axles are further apart in time than the last's.
  const double v_first = 2.9 / (p.axle_times[1] - p.axle_times[0]);
  const double v_last = 2.9 / (p.axle_times.back() - p.axle_times[p.axle_times.size() - 2]);
  const double rel = (v_last - v_first) / 40.0;
  // Each bogie's mean speed is sampled 2.9 m inside the interval ends.
  const double expected = 0.02 * (T - 2.9 / 40.0) / T;
  EXPECT_NEAR(rel, expected, 1e-6) << "exact to first order in the drift";
}

TEST(PassageTruth, BogiesAndCabinBogieForLeadingAndTrailingPowerCar) {
  for (int coaches : {3, 4, 5}) {
    for (bool leading : {true, false}) {
      PassageSpec spec = quiet_spec();
      spec.n_coaches = coaches;
      spec.power_car_leading = leading;
      Passage p;
      ASSERT_TRUE(synthesize(spec, p).ok());
      const auto cars = x2_cars(coaches, leading);
      const auto offsets = bogie_offsets(cars);
      ASSERT_EQ(p.bogies.size(), 2 * cars.size());
      const int cabin_expected = leading ? static_cast<int>(offsets.size()) - 1 : 0;
      EXPECT_EQ(p.cabin_bogie, cabin_expected) << coaches << " coaches, leading " << leading;
      for (size_t b = 0; b < p.bogies.size(); ++b) {
        const auto& t = p.bogies[b];
        EXPECT_EQ(t.cabin_outer, static_cast<int>(b) == cabin_expected);
        EXPECT_EQ(t.car, static_cast<int>(b / 2));
        EXPECT_EQ(t.power_car, cars[b / 2].power);
        if (b > 0) EXPECT_NEAR(t.dist_prev, offsets[b] - offsets[b - 1], 1e-9);
        else EXPECT_TRUE(std::isnan(t.dist_prev));
        if (b + 1 < offsets.size()) EXPECT_NEAR(t.dist_next, offsets[b + 1] - offsets[b], 1e-9);
        else EXPECT_TRUE(std::isnan(t.dist_next));
      }
      // The power car's bogie pair is 8.975 m apart.
      const size_t pc = leading ? 0 : offsets.size() - 2;
      EXPECT_NEAR(p.bogies[pc].dist_next, 8.975, 1e-9);
    }
  }
}

TEST(PassageTruth, RecordingStartingMidTrainDropsTheBogiesAlreadyPassed) {
  PassageSpec spec = quiet_spec();
  spec.power_car_leading = false;  // cabin car leads: its outer bogie passes first
  spec.speed = 40.0;
  spec.lead_in = -1.0;             // starts 1 s (40 m) after the first axle passed
  Passage p;
  ASSERT_TRUE(synthesize(spec, p).ok());
  const auto offsets = bogie_offsets(x2_cars(5, false));
  const double first_axle = offsets[0] - 1.45;
  int expected = 0;
  for (double c : offsets) expected += (c - 1.45 - first_axle) / 40.0 >= 1.0 ? 1 : 0;
  EXPECT_EQ(static_cast<int>(p.bogies.size()), expected);
  EXPECT_LT(expected, static_cast<int>(offsets.size()));
  EXPECT_EQ(p.cabin_bogie, -1);
  for (const auto& b : p.bogies) EXPECT_FALSE(b.cabin_outer);
  EXPECT_TRUE(std::isnan(p.bogies.front().dist_prev));
  for (double t : p.axle_times) EXPECT_GE(t, 0.0);
}

TEST(PassageTruth, RecordingEndingMidTrainLosesTheTrailingCabinBogie) {
  PassageSpec spec = quiet_spec();
  spec.power_car_leading = true;   // cabin car trails
  spec.lead_out = -0.5;
  Passage p;
  ASSERT_TRUE(synthesize(spec, p).ok());
  EXPECT_EQ(p.cabin_bogie, -1);
  EXPECT_LT(p.bogies.size(), 14u);
  const double end = (p.accel.size() - 1) / spec.fs;
  for (double t : p.axle_times) EXPECT_LE(t, end);
  // The mean speed is over the recorded axles; without drift it is the speed.
  EXPECT_NEAR(p.mean_speed, spec.speed, 1e-9);
  // Same spec but ending 0.05 s after the last axle: the cabin bogie's window (5 m = 0.11 s
  // beyond its centre) is then incomplete, so it is absent, although the bogie is listed.
  spec.lead_out = 0.01;
  ASSERT_TRUE(synthesize(spec, p).ok());
  ASSERT_EQ(p.bogies.size(), 14u);
  EXPECT_TRUE(p.bogies.back().cabin_outer);
  EXPECT_EQ(p.cabin_bogie, -1);
}

TEST(PassageTruth, OtherTrainsHaveNoCabinBogie) {
  PassageSpec spec = quiet_spec();
  spec.train = "EMU4";
  Passage p;
  ASSERT_TRUE(synthesize(spec, p).ok());
  EXPECT_EQ(p.bogies.size(), 8u);
  EXPECT_EQ(p.cabin_bogie, -1);
  EXPECT_NEAR(p.bogies[0].dist_next, 19.0, 1e-9);
  spec.train = "FREIGHT";
  spec.n_coaches = 12;
  spec.speed = 25;
  ASSERT_TRUE(synthesize(spec, p).ok());
  EXPECT_EQ(p.bogies.size(), 26u);
  EXPECT_EQ(p.cabin_bogie, -1);
  // Wagons ride on Y25 bogies with 1.8 m axle spacing.
  EXPECT_NEAR((p.axle_times[5] - p.axle_times[4]) * spec.speed, 1.8, 1e-9);
  for (const auto& b : p.bogies) EXPECT_FALSE(b.power_car || b.cabin_outer);
}

TEST(PassageTruth, ImpactTimesFollowTheScatteredImpactPositions) {
  PassageSpec spec = quiet_spec();
  spec.degradation = 0.5;
  spec.speed = 40;
  for (bool facing : {true, false}) {
    spec.facing = facing;
    Passage p;
    ASSERT_TRUE(synthesize(spec, p).ok());
    ASSERT_EQ(p.impact_times.size(), p.axle_times.size());
    const double dir = facing ? 1 : -1;
    double mean = 0;
    for (size_t j = 0; j < p.axle_times.size(); ++j) {
      // Travel from the sensor to the impact point: dir * (x_impact - x_sensor).
      const double x_impact = spec.sensor_position + dir * (p.impact_times[j] - p.axle_times[j]) * spec.speed;
      EXPECT_GE(x_impact, spec.impact_position - 0.2 - 1e-9);
      EXPECT_LE(x_impact, spec.impact_position + 0.2 + 1e-9);
      mean += x_impact / p.axle_times.size();
    }
    EXPECT_NEAR(mean, spec.impact_position, 0.08) << "28 uniform draws of +-0.2 m";
  }
}

}  // namespace
}  // namespace railcm::synth
