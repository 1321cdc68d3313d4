// Bogie detection and X2 recognition against the synthesizer's truth: bogie centres, the
// cabin-car bogie with the power car leading or trailing, and no cabin car when the
// recording does not show it.
#include "core/monitor/train_layout.hpp"

#include <gtest/gtest.h>

#include "core/monitor/bogie_detection.hpp"
#include "tests/core/monitor/synth_cases.hpp"

namespace railcm {
namespace {

struct LayoutCase {
  const char* name;
  bool leading;
  int coaches;
  double lead_in, lead_out;
  double degradation;
  bool expect_cabin;
};

TEST(TrainLayout, CabinBogieMatchesTruth) {
  const LayoutCase cases[] = {
      {"leading, 5 coaches", true, 5, 1.5, 1.5, 0.3, true},
      {"trailing, 5 coaches", false, 5, 1.5, 1.5, 0.3, true},
      {"leading, 3 coaches, degraded", true, 3, 1.5, 1.5, 0.8, true},
      {"trailing, 6 coaches", false, 6, 1.2, 1.2, 0.2, true},
      {"leading, ends mid-train", true, 5, 1.5, -1.0, 0.3, false},
      {"trailing, starts mid-train", false, 5, -1.0, 1.5, 0.3, false},
  };
  uint64_t seed = 300;
  for (double kmh : {100.0, 160.0, 200.0}) {
    for (const LayoutCase& c : cases) {
      synth::PassageSpec spec;
      spec.speed = kmh * test::kKmh;
      spec.power_car_leading = c.leading;
      spec.n_coaches = c.coaches;
      spec.lead_in = c.lead_in, spec.lead_out = c.lead_out;
      spec.degradation = c.degradation;
      spec.noise_rms = 0.05;
      spec.seed = ++seed;
      const synth::Passage passage = test::make_passage(spec);
      const Vec accel = test::recorded(passage);
      std::vector<BogiePassage> bogies;
      ASSERT_TRUE(detect_bogies(accel, spec.fs, passage.mean_speed, 2.9, bogies).ok());
      // Every true bogie is found within 0.25 m of travel (a 2.5 % shift of the 10 m window).
      // On a badly degraded crossing the impacts, which hit 0.3 +- 0.2 m before each axle
      // reaches the sensor, leak into the band and pull the centres by up to half a metre
      // (measured at 200 km/h, degradation 0.8): still well inside the 10 m window.
      const double tolerance = c.degradation > 0.5 ? 0.6 : 0.25;
      for (const auto& truth : passage.bogies) {
        double nearest = 1e9;
        for (const auto& b : bogies) nearest = std::min(nearest, std::fabs(b.t_center - truth.t_center));
        EXPECT_LT(nearest * passage.mean_speed, tolerance) << c.name << " at " << kmh << " km/h: bogie at " << truth.t_center;
      }
      const TrainLayout layout = recognise_x2(bogies, static_cast<double>(accel.size()) / spec.fs, passage.mean_speed);
      EXPECT_EQ(layout.cabin_bogie >= 0, c.expect_cabin) << c.name << " at " << kmh << " km/h: " << layout.note;
      if (c.expect_cabin && layout.cabin_bogie >= 0) {
        ASSERT_GE(passage.cabin_bogie, 0);
        const double truth = passage.bogies[static_cast<size_t>(passage.cabin_bogie)].t_center;
        const double found = bogies[static_cast<size_t>(layout.cabin_bogie)].t_center;
        EXPECT_LT(std::fabs(found - truth) * passage.mean_speed, tolerance) << c.name << " at " << kmh << " km/h";
        EXPECT_TRUE(layout.is_x2);
        EXPECT_EQ(layout.power_car_first, c.leading);
        EXPECT_EQ(layout.n_cars, c.coaches + 2);
      }
    }
  }
}

TEST(TrainLayout, OtherTrainsAreNotX2) {
  for (const char* train : {"EMU4", "FREIGHT"}) {
    synth::PassageSpec spec;
    spec.train = train;
    spec.speed = 30;
    spec.seed = 5;
    const synth::Passage passage = test::make_passage(spec);
    const Vec accel = test::recorded(passage);
    std::vector<BogiePassage> bogies;
    ASSERT_TRUE(detect_bogies(accel, spec.fs, passage.mean_speed, 2.9, bogies).ok());
    const TrainLayout layout = recognise_x2(bogies, static_cast<double>(accel.size()) / spec.fs, passage.mean_speed);
    EXPECT_FALSE(layout.is_x2) << train;
    EXPECT_EQ(layout.cabin_bogie, -1) << train;
  }
}

}  // namespace
}  // namespace railcm
