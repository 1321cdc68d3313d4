// The train catalogue's checks and the recogniser on a few synthesized passages, against a
// catalogue written here (the shipped one is read from SQL: bench_train_recognition covers it).
#include <gtest/gtest.h>

#include <cmath>

#include "core/monitor/bogie_detection.hpp"
#include "core/monitor/saturation.hpp"
#include "core/monitor/train_recognition.hpp"
#include "tests/core/monitor/synth_cases.hpp"

namespace railcm {
namespace {

constexpr double kTonneRec = 9806.65;

TrainCatalogue x2_and_emu_catalogue() {
  TrainCatalogue c;
  EXPECT_TRUE(c.add_vehicle({"X2-X2", 17.75, {2.9375, 5.8375, 11.9125, 14.8125}, 17.5 * kTonneRec}).ok());
  EXPECT_TRUE(c.add_vehicle({"X2-coach", 24.95, {2.175, 5.075, 19.875, 22.775}, 15.5 * kTonneRec}).ok());
  EXPECT_TRUE(c.add_vehicle({"X2-UB2X", 24.95, {2.175, 5.075, 19.875, 22.775}, 15.5 * kTonneRec}).ok());
  EXPECT_TRUE(c.add_vehicle({"Regina-car", 27.3, {2.8, 5.5, 21.8, 24.5}, 15 * kTonneRec}).ok());
  TrainTypeRow x2{"X2", "high-speed", 1, 2, {{{"X2-X2"}, 1, 1}, {{"X2-coach"}, 2, 7}, {{"X2-UB2X"}, 1, 1}},
                  "X2-UB2X", "rear", 200 / 3.6};
  EXPECT_TRUE(c.add_train(x2).ok());
  TrainTypeRow regina{"Regina", "regional", 1, 3, {{{"Regina-car"}, 2, 2}}, "Regina-car", "front", 200 / 3.6};
  EXPECT_TRUE(c.add_train(regina).ok());
  return c;
}

TEST(TrainCatalogue, RefusesBadRowsNamingThem) {
  TrainCatalogue c;
  Status s = c.add_vehicle({"W", 10, {2, 12}, 1e5});
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("'W'"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("outside [0, 10]"), std::string::npos) << s.message();
  EXPECT_FALSE(c.add_vehicle({"W", 10, {2, 2.5}, 1e5}).ok());  // closer than 1 m
  EXPECT_FALSE(c.add_vehicle({"W", 10, {2, 8}, 0}).ok());
  ASSERT_TRUE(c.add_vehicle({"W", 10, {2, 8}, 1e5}).ok());
  EXPECT_FALSE(c.add_vehicle({"W", 10, {2, 8}, 1e5}).ok());  // twice
  s = c.add_train({"T", "freight", 1, 1, {{{"nope"}, 1, 5}}, "", "", 25});
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("'nope' is not in vehicle_types"), std::string::npos) << s.message();
  EXPECT_FALSE(c.add_train({"unknown", "freight", 1, 1, {{{"W"}, 1, 5}}, "", "", 25}).ok());
  EXPECT_FALSE(c.add_train({"T", "freight", 2, 1, {{{"W"}, 1, 5}}, "", "", 25}).ok());  // units 2..1
  EXPECT_FALSE(c.add_train({"T", "freight", 1, 1, {{{"W"}, 1, 5}}, "W", "", 25}).ok());  // bogie missing
  EXPECT_FALSE(c.add_train({"T", "freight", 1, 1, {{{"W"}, 1, 5}}, "", "", 0}).ok());    // max_speed
  EXPECT_TRUE(c.add_train({"T", "freight", 1, 1, {{{"W"}, 1, 5}}, "W", "front", 25}).ok());
  // 50 alternatives of 64 axles, counted up to 12: 2 x 50 x 64 x 12 slots to read, too many.
  std::vector<std::string> many;
  for (int k = 0; k < 50; ++k) {
    VehicleType v{"V" + std::to_string(k), 100, {}, 1e5};
    for (int a = 0; a < 64; ++a) v.axles.push_back(1.0 + 1.5 * a);
    ASSERT_TRUE(c.add_vehicle(v).ok());
    many.push_back(v.id);
  }
  s = c.add_train({"Big", "freight", 1, 1, {{many, 1, 12}}, "", "", 25});
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("axle slots to read"), std::string::npos) << s.message();
}

TrainRecognition recognise(const TrainCatalogue& catalogue, const synth::PassageSpec& spec, synth::Passage& p) {
  p = test::make_passage(spec);
  const Vec accel = test::recorded(p);
  DetectionSignal signal;
  EXPECT_TRUE(make_detection_signal(accel, p.fs, signal).ok());
  TrainRecognition r;
  EXPECT_TRUE(TrainRecogniser(catalogue).recognise(signal, r, clipping_marks(accel, p.fs)).ok());
  return r;
}

TEST(TrainRecognition, ReadsX2SetsEitherWayRoundWithTheirSpeedAndCabinBogie) {
  const TrainCatalogue catalogue = x2_and_emu_catalogue();
  for (bool leading : {true, false}) {
    synth::PassageSpec spec;
    spec.train = "X2", spec.n_coaches = 5, spec.power_car_leading = leading, spec.speed = 47.0;
    spec.speed_drift = 0.015, spec.noise_rms = 0.03, spec.seed = leading ? 3 : 4;
    synth::Passage p;
    const TrainRecognition r = recognise(catalogue, spec, p);
    ASSERT_EQ(r.train_type, "X2") << r.note;
    ASSERT_TRUE(r.speed.has_value());
    EXPECT_NEAR(*r.speed / p.mean_speed, 1.0, 0.01);
    EXPECT_EQ(r.vehicles, 7);
    const std::optional<BogiePassage> cabin = reference_bogie(r, catalogue, (p.accel.size() - 1) / p.fs);
    ASSERT_TRUE(cabin.has_value());
    ASSERT_GE(p.cabin_bogie, 0);
    EXPECT_NEAR(cabin->t_center, p.bogies[static_cast<size_t>(p.cabin_bogie)].t_center, 0.2 / p.mean_speed);
  }
}

TEST(TrainRecognition, AnEmuOfNoCatalogueTypeIsUnknownWithoutSpeed) {
  const TrainCatalogue catalogue = x2_and_emu_catalogue();
  synth::PassageSpec spec;
  spec.train = "EMU4", spec.speed = 40.0, spec.noise_rms = 0.03, spec.seed = 5;  // 26.25 m cars
  synth::Passage p;
  const TrainRecognition r = recognise(catalogue, spec, p);
  EXPECT_EQ(r.train_type, "unknown");
  EXPECT_FALSE(r.speed.has_value());
  EXPECT_FALSE(r.note.empty());
}

TEST(TrainCatalogue, AUnitOfAlikeSymmetricCarsReadsTheSameEitherWay) {
  const TrainCatalogue catalogue = x2_and_emu_catalogue();
  EXPECT_FALSE(unit_is_palindrome(catalogue.trains()[0], catalogue));  // power car at one end only
  EXPECT_TRUE(unit_is_palindrome(catalogue.trains()[1], catalogue));   // two alike Regina cars
}

TEST(TrainRecognition, ClippingShowsAsARepeatedRailValue) {
  Vec x(2000);
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = 100.0 * std::sin(0.01 * static_cast<double>(i)) + 0.37 * std::sin(0.7 * i);
  EXPECT_FALSE(shows_clipping(x));
  EXPECT_TRUE(shows_clipping(x.cwiseMin(80.0).cwiseMax(-80.0)));
  EXPECT_FALSE(shows_clipping(Vec::Zero(100)));
}

// Coaches and wagons whose axles are the coaches' scaled by 0.75: read without the locomotive
// that only one of the two types has, the axles cannot tell the trains apart, nor their speeds.
TrainCatalogue aliased_catalogue() {
  TrainCatalogue c;
  const VehicleType coach{"coach", 26.4, {2.45, 4.95, 21.45, 23.95}, 12 * kTonneRec};
  VehicleType wagon{"wagon", 0.75 * coach.length, {}, 20 * kTonneRec};
  for (double x : coach.axles) wagon.axles.push_back(0.75 * x);
  EXPECT_TRUE(c.add_vehicle(coach).ok());
  EXPECT_TRUE(c.add_vehicle(wagon).ok());
  EXPECT_TRUE(c.add_vehicle({"loco", 15.52, {2.56, 5.26, 10.26, 12.96}, 19.5 * kTonneRec}).ok());
  EXPECT_TRUE(c.add_train({"coaches", "passenger", 1, 1, {{{"loco"}, 1, 1}, {{"coach"}, 3, 10}}, "loco", "rear", 160 / 3.6}).ok());
  EXPECT_TRUE(c.add_train({"wagons", "freight", 1, 1, {{{"wagon"}, 5, 30}}, "", "", 160 / 3.6}).ok());
  return c;
}

synth::PassageSpec coach_train(bool loco_in_view) {
  const TrainCatalogue c = aliased_catalogue();
  synth::PassageSpec spec;
  spec.vehicles.push_back({"loco", 15.52, {2.56, 5.26, 10.26, 12.96}, 19.5 * kTonneRec});
  for (int k = 0; k < 6; ++k) spec.vehicles.push_back({"coach", 26.4, {2.45, 4.95, 21.45, 23.95}, 12 * kTonneRec});
  spec.speed = 38.0, spec.noise_rms = 0.03, spec.degradation = 0.2, spec.seed = 11;
  if (!loco_in_view) spec.lead_in = -30.0 / spec.speed;  // starts 30 m into the train
  return spec;
}

TEST(TrainRecognition, VehiclesThatAnotherTypesScaleAreAmbiguousWithoutASpeed) {
  const TrainCatalogue catalogue = aliased_catalogue();
  synth::Passage p;
  const TrainRecognition cut = recognise(catalogue, coach_train(false), p);
  EXPECT_EQ(cut.train_type, "unknown");
  EXPECT_FALSE(cut.speed.has_value());
  EXPECT_TRUE(cut.ambiguous);
  EXPECT_NE(cut.note.find("scaled"), std::string::npos) << cut.note;
  // With the locomotive in view, the coaches' type alone fits.
  const TrainRecognition whole = recognise(catalogue, coach_train(true), p);
  ASSERT_EQ(whole.train_type, "coaches") << whole.note;
  EXPECT_NEAR(*whole.speed / p.mean_speed, 1.0, 0.01);
}

// What the axles cannot tell, the source's reported type (train-describer data) can: the cut
// coach train reported as coaches reads as coaches at its speed, flagged as settled by the report;
// reported as a type the axles do not read as, it stays unknown.
TEST(TrainRecognition, TheReportedTypeSettlesWhatTheAxlesCannot) {
  const TrainCatalogue catalogue = aliased_catalogue();
  const synth::Passage p = test::make_passage(coach_train(false));
  const Vec accel = test::recorded(p);
  DetectionSignal signal;
  ASSERT_TRUE(make_detection_signal(accel, p.fs, signal).ok());
  const TrainRecogniser recogniser(catalogue);
  TrainRecognition r;
  ASSERT_TRUE(recogniser.recognise(signal, r, clipping_marks(accel, p.fs), "coaches").ok());
  ASSERT_EQ(r.train_type, "coaches") << r.note;
  EXPECT_TRUE(r.settled_by_report);
  EXPECT_FALSE(r.ambiguous);
  EXPECT_NEAR(*r.speed / p.mean_speed, 1.0, 0.01);
  // Reported as wagons, it is the wagons' reading: their speed, three quarters of the coaches'.
  ASSERT_TRUE(recogniser.recognise(signal, r, clipping_marks(accel, p.fs), "wagons").ok());
  ASSERT_EQ(r.train_type, "wagons") << r.note;
  EXPECT_TRUE(r.settled_by_report);
  EXPECT_NEAR(*r.speed / (0.75 * p.mean_speed), 1.0, 0.01);
  ASSERT_TRUE(recogniser.recognise(signal, r, clipping_marks(accel, p.fs), "X2").ok());
  EXPECT_EQ(r.train_type, "unknown");
  EXPECT_FALSE(r.speed.has_value());
  EXPECT_FALSE(r.settled_by_report);
}

// At a crossing in the worst fixture crossing's state (VAD 131: degradation 1, UIC60, ±100 g, most
// passages clipped), the heaviest impacts displace an axle's pulse by up to half a metre or add a
// weak pulse beside it; the reading passes over them. Wanted: three in four X2 passages typed
// there, every one at its speed.
TEST(TrainRecognition, PulsesDisplacedByViolentImpactsDoNotHideTheTrain) {
  const TrainCatalogue catalogue = x2_and_emu_catalogue();
  int displaced = 0, recognised = 0;
  constexpr int kPassages = 12;
  for (int k = 0; k < kPassages; ++k) {
    synth::PassageSpec spec;
    spec.train = "X2", spec.n_coaches = 5, spec.power_car_leading = k % 2 == 0;
    spec.speed = 34.0 + 0.5 * k, spec.speed_drift = 0.01, spec.support = "stiff", spec.sensor_position = 0.9;
    spec.degradation = 1.0, spec.noise_rms = 0.03, spec.range_g = 100, spec.seed = 100 + k;
    synth::Passage p;
    const TrainRecognition r = recognise(catalogue, spec, p);
    if (r.train_type != "X2") continue;
    ++recognised;
    displaced += r.displaced_axles + r.spurious_pulses;
    EXPECT_NEAR(*r.speed / p.mean_speed, 1.0, 0.01) << "passage " << k;
  }
  EXPECT_GE(4 * recognised, 3 * kPassages);
  EXPECT_GT(displaced, 0);  // the case arises
}

// At the worst crossing state with a ±50 g sensor every passage clips, and each clipped strike
// bends the quasi-static band as much as an axle's pulse: the band shows no train. The strikes
// do: wanted, seven in eight X2 passages typed from them at their speed; and a set with one coach
// 5 % longer than the catalogue's, read from its strikes too, 'unknown'.
TEST(TrainRecognition, ClippedRecordingsAreReadFromTheirStrikes) {
  const TrainCatalogue catalogue = x2_and_emu_catalogue();
  int from_strikes = 0;
  constexpr int kPassages = 8;
  for (int k = 0; k < kPassages; ++k) {
    synth::PassageSpec spec;
    spec.train = "X2", spec.n_coaches = 4 + k % 3, spec.power_car_leading = k % 2 == 0;
    spec.speed = 40.0 + 1.5 * k, spec.speed_drift = 0.01, spec.support = "stiff", spec.sensor_position = 0.9;
    spec.degradation = 1.0, spec.noise_rms = 0.05, spec.range_g = 50, spec.seed = 300 + k;
    synth::Passage p;
    const TrainRecognition r = recognise(catalogue, spec, p);
    ASSERT_TRUE(p.clipped) << "passage " << k;
    EXPECT_TRUE(r.train_type == "X2" || r.train_type == "unknown") << "passage " << k << ": " << r.train_type;
    if (r.train_type != "X2") continue;
    from_strikes += r.from_strikes;
    EXPECT_NEAR(*r.speed / p.mean_speed, 1.0, 0.01) << "passage " << k;
  }
  EXPECT_GE(8 * from_strikes, 7 * kPassages);
}

TEST(TrainRecognition, ANearMissReadFromItsStrikesIsUnknown) {
  const TrainCatalogue catalogue = x2_and_emu_catalogue();
  const VehicleType& coach = catalogue.vehicles()[1];
  int unknown = 0;
  constexpr int kPassages = 6;
  for (int k = 0; k < kPassages; ++k) {
    synth::PassageSpec spec;
    spec.vehicles.push_back({"X2-X2", 17.75, {2.9375, 5.8375, 11.9125, 14.8125}, 17.5 * kTonneRec});
    for (int c = 0; c < 5; ++c) {
      synth::VehicleSpec v{coach.id, coach.length, coach.axles, coach.axle_load};
      if (c == 1 + k % 3) {  // 5 % longer
        v.length *= 1.05;
        for (double& x : v.axles) x *= 1.05;
      }
      spec.vehicles.push_back(v);
    }
    spec.vehicles.push_back({"X2-UB2X", 24.95, {2.175, 5.075, 19.875, 22.775}, 15.5 * kTonneRec});
    spec.speed = 42.0 + k, spec.support = "stiff", spec.sensor_position = 0.9, spec.degradation = 1.0;
    spec.noise_rms = 0.05, spec.range_g = 50, spec.seed = 400 + k;
    synth::Passage p;
    const TrainRecognition r = recognise(catalogue, spec, p);
    ASSERT_TRUE(p.clipped) << "passage " << k;
    unknown += r.train_type == "unknown";
    EXPECT_FALSE(r.speed.has_value() && r.train_type != "unknown") << "passage " << k << " read as " << r.train_type;
  }
  EXPECT_EQ(unknown, kPassages);
}

TEST(TrainRecognition, ClippingBurstsAreOnePerImpact) {
  Vec x = Vec::Zero(4000);
  for (double at : {0.5, 0.9, 1.31}) {  // s; three bursts of ringing at 500 Hz, 10 ms long
    const auto i0 = static_cast<Eigen::Index>(at * 2000);
    for (Eigen::Index i = 0; i < 20; ++i) {
      const double t = static_cast<double>(i);
      x[i0 + i] = 900.0 * std::exp(-t / 12.0) * std::sin(0.5 * M_PI * t + 0.3 + at);
    }
  }
  const Vec clipped = x.cwiseMin(490.0).cwiseMax(-490.0);
  const std::vector<double> bursts = clipping_bursts(clipped, 2000);
  ASSERT_EQ(bursts.size(), 3u);
  EXPECT_NEAR(bursts[0], 0.5, 0.003);
  EXPECT_NEAR(bursts[2], 1.31, 0.003);
  EXPECT_TRUE(clipping_bursts(x, 2000).empty());
}

TEST(TrainRecognition, QuietRecordingIsUnknown) {
  const TrainCatalogue catalogue = x2_and_emu_catalogue();
  DetectionSignal signal;
  ASSERT_TRUE(make_detection_signal(Vec::Zero(16000), 2000, signal).ok());
  TrainRecognition r;
  ASSERT_TRUE(TrainRecogniser(catalogue).recognise(signal, r).ok());
  EXPECT_EQ(r.train_type, "unknown");
  EXPECT_FALSE(r.speed.has_value());
}

}  // namespace
}  // namespace railcm
