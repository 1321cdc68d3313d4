// The scanner-like generator and the fixture crossings: scans as issue 5 asks for them
// (rotation <= 5 deg per axis, noise 0.035 mm, outliers, >= 5 % holes, 1.8-2.7 m long) and the
// degraded panels ranked as in the paper, with the severities of fixtures/synth/crossing_condition.csv.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "core/geo/crossing_profiles.hpp"
#include "fixtures/geometry/design_kinematics.hpp"
#include "fixtures/geometry/fixture_crossings.hpp"
#include "fixtures/geometry/scan_generator.hpp"

namespace railcm::geofix {
namespace {

TEST(FixtureScan, NoiseRotationHolesAndOutliersAsSpecified) {
  FixtureCrossing f;
  ASSERT_TRUE(find_fixture_crossing("NOMINAL", f).ok());
  ScanSpec spec = f.scan;
  spec.x_begin = 0.6;  // a short stretch of flat nose and wing top is enough here
  spec.x_end = 1.2;
  spec.seed = 7;
  GeneratedScan scan;
  ASSERT_TRUE(generate_scan(f.geometry, spec, scan).ok());
  for (double a : scan.angles) EXPECT_LE(std::abs(a), 5.0 * M_PI / 180.0);
  EXPECT_GE(scan.hole_fraction, 0.05);
  // Back to the track frame with the generator's transform: heights on the flat tops scatter
  // by the noise alone; outliers are 2..10 mm off.
  const auto& R = scan.rotation;
  double sum = 0, sum2 = 0;
  long long flat = 0, far = 0;
  for (size_t p = 0; p < scan.cloud.size(); ++p) {
    const double d[3] = {scan.cloud.x[p] - scan.origin[0], scan.cloud.y[p] - scan.origin[1], scan.cloud.z[p] - scan.origin[2]};
    double t[3];
    for (int i = 0; i < 3; ++i) t[i] = R[size_t(i * 3)] * d[0] + R[size_t(i * 3 + 1)] * d[1] + R[size_t(i * 3 + 2)] * d[2];
    geo::RailPart part;
    const double truth = geo::crossing_height(f.geometry, t[0], t[1], part);
    if (!std::isfinite(truth)) continue;
    const double e = t[2] - truth;
    if (std::abs(e) > 1.5e-3) {
      ++far;
      continue;
    }
    geo::RailPart pa;
    const double slope = (geo::crossing_height(f.geometry, t[0], t[1] + 1e-3, pa) - truth) / 1e-3;
    if (truth != 0.0 || slope != 0.0) continue;
    sum += e;
    sum2 += e * e;
    ++flat;
  }
  ASSERT_GT(flat, 10000);
  const double sd = std::sqrt(sum2 / double(flat) - (sum / double(flat)) * (sum / double(flat)));
  EXPECT_NEAR(sd, spec.noise, 0.1 * spec.noise) << "height noise on the flat tops";
  EXPECT_NEAR(double(far), double(scan.outliers), 0.1 * double(scan.outliers) + 5) << "outliers 2..10 mm off";
  EXPECT_NEAR(double(scan.outliers) / double(scan.cloud.size()), spec.outlier_share, 0.3 * spec.outlier_share);
}

// fixtures/synth/crossing_condition.csv: crossing_id -> degradation (the synthesizer's ranking).
std::map<std::string, double> catalogue_severities() {
  std::string path = __FILE__;
  path = path.substr(0, path.rfind("/tests/")) + "/fixtures/synth/crossing_condition.csv";
  std::ifstream in(path);
  std::map<std::string, double> out;
  std::string line;
  std::getline(in, line);
  std::istringstream head(line);
  std::string field;
  int column = 0, wanted = -1;
  while (std::getline(head, field, ',')) {
    if (field == "degradation") wanted = column;
    ++column;
  }
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string id;
    std::getline(row, id, ',');
    for (int c = 1; std::getline(row, field, ','); ++c)
      if (c == wanted) out[id] = std::stod(field);
  }
  return out;
}

TEST(FixtureScan, SevenCrossingsRankedAsInThePaper) {
  const auto& list = fixture_crossings();
  ASSERT_EQ(list.size(), 7u);
  EXPECT_EQ(list[0].id, "NOMINAL");
  EXPECT_EQ(list[0].severity, 0.0);
  const auto severities = catalogue_severities();
  ASSERT_EQ(severities.size(), 6u) << "fixtures/synth/crossing_condition.csv not found or changed";
  std::map<std::string, double> difference;
  for (const FixtureCrossing& c : list) {
    const double length = c.scan.x_end - c.scan.x_begin;
    EXPECT_GE(length, 1.8) << c.id;
    EXPECT_LE(length, 2.7) << c.id;
    EXPECT_LT(c.scan.x_begin, c.geometry.knuckle_x()) << c.id << ": the scan begins ahead of the knuckle";
    if (c.id != "NOMINAL") {
      ASSERT_TRUE(severities.count(c.id)) << c.id;
      EXPECT_EQ(c.severity, severities.at(c.id)) << c.id;
    }
    EXPECT_TRUE(c.direction == "facing" || c.direction == "trailing");
    // Nose-wing height difference at 500 mm at the cone-angle reference points (the paper's Figure 5).
    geo::CrossingProfiles p;
    ASSERT_TRUE(geo::sample_crossing_profiles(c.geometry, 0.4, 0.6, 0.01, -0.08, 0.08, 1e-4, p).ok());
    ASSERT_TRUE(geo::nose_wing_height_difference(p, 0.5, -0.025, 0.055, difference[c.id]).ok()) << c.id;
  }
  // HO 22A hardly changed, VAD 131 severely degraded: the height difference grows with severity,
  // and VAD 131's exceeds HO 22A's by about 1 mm (the paper: 4.5 vs 3.5 mm).
  for (const FixtureCrossing& a : list)
    for (const FixtureCrossing& b : list)
      if (a.severity < b.severity) {
        EXPECT_LT(difference[a.id], difference[b.id]) << a.id << " vs " << b.id;
      }
  EXPECT_NEAR(difference["VAD 131"] - difference["HO 22A"], 1.0e-3, 0.15e-3);
  EXPECT_LT(difference["HO 22A"] - difference["NOMINAL"], 0.2e-3) << "HO 22A hardly changed";
  // The absolute figures (section 2.1.2): about 3.5 mm on HO 22A and 4.5 mm on VAD 131. The nominal
  // nose ramp was derived from the first (nominal_crossing.md); the second follows from the
  // degradation model, fixed independently.
  EXPECT_NEAR(difference["HO 22A"], 3.5e-3, 0.3e-3);
  EXPECT_NEAR(difference["VAD 131"], 4.5e-3, 0.3e-3);
  // The closed form of nominal_crossing.md: wing corner 7.47 mm from its edge, nose corner 7.5 mm,
  // ramp 6 mm * (1 - 0.5 / X) with X = 18.5 * (74.7 - 12) mm, HO 22A's nose wear 0.1 * 1.5 mm *
  // 0.5 * (1 + cos(0.4 pi)).
  const double r = 13.0, x_full = 18.5 * (74.7 - 12.0), u_wing = 55.0 - (-32.5 + 12.0 + 500.0 / 18.5 + 41.0);
  const double corner_nose = r - std::sqrt(r * r - (r - 7.5) * (r - 7.5));
  const double corner_wing = r - std::sqrt(r * r - (r - u_wing) * (r - u_wing));
  const double ramp = 6.0 * (1.0 - 500.0 / x_full), wear = 0.1 * 1.5 * 0.5 * (1.0 + std::cos(0.4 * M_PI));
  EXPECT_NEAR(difference["NOMINAL"], 1e-3 * (ramp + corner_nose - corner_wing), 2e-9);  // z stored as float32
  EXPECT_NEAR(difference["HO 22A"], 1e-3 * (ramp + corner_nose - corner_wing + wear), 2e-9);
}

// The smooth state of severity s, without the late stage (what the batter studies below are
// added to).
geo::CrossingGeometry smooth_state(double severity) {
  geo::CrossingGeometry g = degraded_geometry(severity);
  g.nose_batter_depth = 0;
  g.wing_batter_depth = 0;
  return g;
}

// The late stage (degraded_crossings.md, "The late stage"): only the panel past s = 0.5 carries it
// (VAD 131 in full), a study batter replaces it, and the nose and wing rail are lower by its two
// raised cosines where they are written to be.
TEST(FixtureScan, LateStageOnlyOnTheSeverelyDegradedPanel) {
  EXPECT_EQ(late_stage_weight(0.0), 0.0);
  EXPECT_EQ(late_stage_weight(0.5), 0.0);
  EXPECT_DOUBLE_EQ(late_stage_weight(0.75), 0.5);
  EXPECT_EQ(late_stage_weight(1.0), 1.0);
  for (const FixtureCrossing& c : fixture_crossings()) {
    const double expected = c.id == "VAD 131" ? 1.0 : 0.0;
    EXPECT_EQ(c.geometry.nose_batter_depth, expected * kLateNoseBatterAtFull) << c.id;
    EXPECT_EQ(c.geometry.wing_batter_depth, expected * kLateWingBatterAtFull) << c.id;
  }
  EXPECT_EQ(degraded_geometry(1.0, LandingZoneBatter::kAsBuilt).wing_batter_depth, 0.0);
  const geo::CrossingGeometry late = degraded_geometry(1.0), smooth = smooth_state(1.0);
  // Nose (y = -25 mm) at the nose batter's centre, wing rail (y = +55 mm) at the wing batter's:
  // each lowers its rail by its full depth there, plus the other's raised cosine at that x.
  auto rc = [](double x, double c, double l) { return std::abs(x - c) < l ? 0.5 * (1 + std::cos(M_PI * (x - c) / l)) : 0.0; };
  for (const double x : {kLateNoseBatterCentre, kLateWingBatterCentre}) {
    geo::CrossingProfiles p;
    double d_late = 0, d_smooth = 0;
    ASSERT_TRUE(geo::sample_crossing_profiles(late, x - 0.05, x + 0.05, 0.01, -0.08, 0.08, 1e-4, p).ok());
    ASSERT_TRUE(geo::nose_wing_height_difference(p, x, -0.025, 0.055, d_late).ok());
    ASSERT_TRUE(geo::sample_crossing_profiles(smooth, x - 0.05, x + 0.05, 0.01, -0.08, 0.08, 1e-4, p).ok());
    ASSERT_TRUE(geo::nose_wing_height_difference(p, x, -0.025, 0.055, d_smooth).ok());
    const double expected = kLateNoseBatterAtFull * rc(x, kLateNoseBatterCentre, kLateNoseBatterHalfLength) -
                            kLateWingBatterAtFull * rc(x, kLateWingBatterCentre, kLateWingBatterHalfLength);
    EXPECT_NEAR(d_late - d_smooth, expected, 1e-7) << "x = " << x;  // z stored as float32
  }
}

// The landing-zone batter studied for VAD 131 (degraded_crossings.md) is not in the fixtures, and
// where asked for it leaves the paper's datum (the nose-wing difference at 500 mm) of the smooth
// state unchanged.
TEST(FixtureScan, LandingZoneBatterOnlyWhenAskedAndZeroAt500mm) {
  const geo::CrossingGeometry with = degraded_geometry(1.0, LandingZoneBatter::kAsBuilt), without = smooth_state(1.0);
  EXPECT_EQ(with.nose_batter_depth, kNoseBatterAtFull);
  EXPECT_EQ(degraded_geometry(0.5, LandingZoneBatter::kAsBuilt).nose_batter_depth, 0.5 * kNoseBatterAtFull);
  double d_with = 0, d_without = 0;
  geo::CrossingProfiles p;
  ASSERT_TRUE(geo::sample_crossing_profiles(with, 0.4, 0.6, 0.01, -0.08, 0.08, 1e-4, p).ok());
  ASSERT_TRUE(geo::nose_wing_height_difference(p, 0.5, -0.025, 0.055, d_with).ok());
  ASSERT_TRUE(geo::sample_crossing_profiles(without, 0.4, 0.6, 0.01, -0.08, 0.08, 1e-4, p).ok());
  ASSERT_TRUE(geo::nose_wing_height_difference(p, 0.5, -0.025, 0.055, d_without).ok());
  EXPECT_EQ(d_with, d_without);
  // Inside the zone the nose is lower by the batter (the difference grows by its raised cosine;
  // the station at 0.27 m, 5 mm from the centre).
  const double x = 0.27, batter = kNoseBatterAtFull * 0.5 * (1 + std::cos(M_PI * (x - kNoseBatterCentre) / kNoseBatterHalfLength));
  ASSERT_TRUE(geo::sample_crossing_profiles(with, 0.2, 0.3, 0.01, -0.08, 0.08, 1e-4, p).ok());
  ASSERT_TRUE(geo::nose_wing_height_difference(p, x, -0.025, 0.055, d_with).ok());
  ASSERT_TRUE(geo::sample_crossing_profiles(without, 0.2, 0.3, 0.01, -0.08, 0.08, 1e-4, p).ok());
  ASSERT_TRUE(geo::nose_wing_height_difference(p, x, -0.025, 0.055, d_without).ok());
  EXPECT_NEAR(d_with - d_without, batter, 1e-8);
}

// The batter over the worn panel's landing zone (degraded_crossings.md): not in the
// fixtures either; its zone is the one written there (zero at 0.228 and 0.486 m, so the paper's
// datum at 500 mm is unchanged), scaled by severity, and at 0.36 m the nose is lower by its
// raised cosine.
TEST(FixtureScan, WornPanelBatterOnlyWhenAskedOverItsWrittenZone) {
  EXPECT_DOUBLE_EQ(kWornZoneBatterCentre - kWornZoneBatterHalfLength, 0.228);
  EXPECT_DOUBLE_EQ(kWornZoneBatterCentre + kWornZoneBatterHalfLength, 0.486);
  const geo::CrossingGeometry with = degraded_geometry(1.0, LandingZoneBatter::kWornPanel), without = smooth_state(1.0);
  EXPECT_EQ(with.nose_batter_depth, kWornZoneBatterAtFull);
  EXPECT_EQ(degraded_geometry(0.5, LandingZoneBatter::kWornPanel).nose_batter_depth, 0.5 * kWornZoneBatterAtFull);
  EXPECT_EQ(degraded_geometry(1.0, LandingZoneBatter::kWornPanel).nose_batter_centre, kWornZoneBatterCentre);
  for (const double x : {0.36, 0.5}) {
    const double u = (x - kWornZoneBatterCentre) / kWornZoneBatterHalfLength;
    const double batter = std::abs(u) < 1 ? kWornZoneBatterAtFull * 0.5 * (1 + std::cos(M_PI * u)) : 0.0;
    double d_with = 0, d_without = 0;
    geo::CrossingProfiles p;
    ASSERT_TRUE(geo::sample_crossing_profiles(with, x - 0.05, x + 0.05, 0.01, -0.08, 0.08, 1e-4, p).ok());
    ASSERT_TRUE(geo::nose_wing_height_difference(p, x, -0.025, 0.055, d_with).ok());
    ASSERT_TRUE(geo::sample_crossing_profiles(without, x - 0.05, x + 0.05, 0.01, -0.08, 0.08, 1e-4, p).ok());
    ASSERT_TRUE(geo::nose_wing_height_difference(p, x, -0.025, 0.055, d_without).ok());
    EXPECT_NEAR(d_with - d_without, batter, 1e-8) << "x = " << x;
  }
}


// The sizing of the late stage (degraded_crossings.md, fixtures/geometry/size-late-stage) holds
// for the adopted numbers on the design surface: the datum about 4.5 mm and all 19 dips within
// 17.5-28 mrad, also with the wing batter 0.01 m off and the nose batter 0.1 mm off; without the
// late stage the smooth state's 10.4-13.1 mrad come back. (The band is the sizing's input; this
// pins it, the scanned panel is checked in geometry_study_test.cc.)
TEST(FixtureScan, LateStageSizingHoldsOnTheDesignSurface) {
  std::vector<geo::NamedWheelProfile> wheels;
  ASSERT_TRUE(geo::make_wheel_set(1e-4, wheels).ok());
  FixtureCrossing vad;
  ASSERT_TRUE(find_fixture_crossing("VAD 131", vad).ok());
  // The datum (NaN when the kinematics fail) after checking the 19 dips against [dip_lo, dip_hi].
  auto check = [&](const geo::CrossingGeometry& g, double dip_lo, double dip_hi, const char* label) {
    DesignKinematics k;
    const Status status = design_kinematics(g, wheels, k);
    EXPECT_TRUE(status.ok()) << label << ": " << status.message();
    EXPECT_EQ(k.wheels.size(), 19u) << label;
    if (!status.ok() || k.wheels.empty()) return std::nan("");
    double lo = 1, hi = -1;
    for (const auto& w : k.wheels) {
      lo = std::min(lo, w.dip_angle);
      hi = std::max(hi, w.dip_angle);
    }
    EXPECT_GE(lo, dip_lo) << label;
    EXPECT_LE(hi, dip_hi) << label;
    return k.datum;
  };
  EXPECT_NEAR(check(vad.geometry, 17.5e-3, 28e-3, "adopted"), 4.5e-3, 0.15e-3);
  for (const double sign : {1.0, -1.0}) {
    geo::CrossingGeometry g = vad.geometry;
    ASSERT_TRUE(set_degradation_knob("wing_batter_centre", kLateWingBatterCentre + 0.01 * sign, g).ok());
    ASSERT_TRUE(set_degradation_knob("nose_batter_depth", 1e3 * kLateNoseBatterAtFull + 0.1 * sign, g).ok());
    check(g, 17.5e-3, 28e-3, sign > 0 ? "perturbed up" : "perturbed down");
  }
  const geo::CrossingGeometry smooth = smooth_state(1.0);
  check(smooth, 10.0e-3, 13.5e-3, "without the late stage");
  geo::CrossingGeometry g = vad.geometry;
  EXPECT_FALSE(set_degradation_knob("no_such_knob", 1.0, g).ok());
  EXPECT_FALSE(set_degradation_knob("wing_batter_half_length", -0.1, g).ok());
}

// The hollow-groove study's spec (railcm-geometry design ... hollow=, RAILCM_GEO_STUDY_HOLLOW):
// five numbers in mm, depths >= 0, half width > 0; a bad spec names itself and changes nothing.
TEST(FixtureScan, HollowGroovesParseFromMillimetres) {
  geo::HollowGrooves h;
  ASSERT_TRUE(parse_hollow_grooves("3.1,3.5,3.9,-10,50", h).ok());
  EXPECT_DOUBLE_EQ(h.depth[0], 3.1e-3);
  EXPECT_DOUBLE_EQ(h.depth[2], 3.9e-3);
  EXPECT_DOUBLE_EQ(h.centre, -10e-3);
  EXPECT_DOUBLE_EQ(h.half_width, 50e-3);
  for (const char* bad : {"", "3.1,3.5,3.9,-10", "3.1,3.5,3.9,-10,50,1", "3.1;3.5;3.9;-10;50", "a,3.5,3.9,-10,50",
                          "-0.1,3.5,3.9,-10,50", "3.1,3.5,3.9,-10,0", "3.1,3.5,3.9,-10,nan"}) {
    geo::HollowGrooves kept = h;
    const Status s = parse_hollow_grooves(bad, kept);
    EXPECT_FALSE(s.ok()) << "'" << bad << "'";
    EXPECT_EQ(kept.depth[0], h.depth[0]) << "'" << bad << "'";
  }
  EXPECT_NE(parse_hollow_grooves("x,1,1,0,40", h).message().find("'x,1,1,0,40'"), std::string::npos);
}


// Least-squares slope of z over x in [x0, x1).
double slope_over(const std::vector<double>& x, const std::vector<double>& z, double x0, double x1) {
  double n = 0, sx = 0, sz = 0, sxx = 0, sxz = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    if (x[i] < x0 || x[i] >= x1 || !std::isfinite(z[i])) continue;
    n += 1, sx += x[i], sz += z[i], sxx += x[i] * x[i], sxz += x[i] * z[i];
  }
  return (n * sxz - sx * sz) / (n * sxx - sx * sx);
}

// What the hollow-groove study found (docs/geometry.md, "Hollow grooves and the late side of
// Figure 14a"), on the nominal design surface as design_kinematics samples it:
//  - on the wing rail alone S1002 descends at its field-side cone (section A, 1:15) times the
//    crossing angle (1:18.5): 3.604 mrad, until its field-side edge starts to roll off the
//    diverging wing rail, from about 0.60 m on, where the descent steepens to more than twice that;
//  - so only a wheel that lands well past 0.60 m gets a dip above the regular wheels': the stored
//    hollow wheels land before 0.6 m with S1002's dip; the study's deeper grooves, reaching over
//    the flange root, land past 0.65 m with larger dips than any regular wheel.
TEST(FixtureScan, LateLandingWheelsRollOffTheWingRail) {
  const geo::CrossingGeometry nominal;
  geo::CrossingProfiles profiles;
  geo::RunningSurface surface;
  ASSERT_TRUE(design_surface(nominal, profiles, surface).ok());
  geo::WheelProfile s1002;
  ASSERT_TRUE(geo::make_s1002(1e-4, s1002).ok());
  geo::WheelTrajectory t;
  ASSERT_TRUE(geo::wheel_trajectory(surface, s1002, design_trajectory_options(), t).ok());
  const double cone_times_angle = -(1.0 / 15.0) / nominal.angle_ratio;
  const double before = slope_over(t.x, t.z_wing, 0.40, 0.55), after = slope_over(t.x, t.z_wing, 0.62, 0.70);
  std::printf("S1002 on the wing rail alone: %.3f mrad over 0.40-0.55 m, %.3f mrad over 0.62-0.70 m (cone x angle %.3f)\n",
              1e3 * before, 1e3 * after, 1e3 * cone_times_angle);
  EXPECT_NEAR(before, cone_times_angle, 0.02e-3);
  EXPECT_LT(after, 2.0 * cone_times_angle);

  std::vector<geo::NamedWheelProfile> stored, deeper;
  ASSERT_TRUE(geo::make_wheel_set(1e-4, stored).ok());
  ASSERT_TRUE(geo::make_wheel_set(1e-4, deeper, geo::HollowGrooves{{0.0031, 0.0035, 0.0039}, -0.010, 0.050}).ok());
  DesignKinematics ks, kd;
  ASSERT_TRUE(design_kinematics(nominal, stored, ks).ok());
  ASSERT_TRUE(design_kinematics(nominal, deeper, kd).ok());
  double regular_max = 0;
  for (int k = 0; k < 16; ++k) regular_max = std::max(regular_max, ks.wheels[k].dip_angle);
  for (int k = 16; k < 19; ++k) {
    const WheelKinematics &s = ks.wheels[k], &d = kd.wheels[k];
    std::printf("%s: stored %.3f m %.2f mrad, deeper groove %.3f m %.2f mrad (regular wheels up to %.2f mrad)\n",
                s.wheel_id.c_str(), s.transition, 1e3 * s.dip_angle, d.transition, 1e3 * d.dip_angle, 1e3 * regular_max);
    EXPECT_LT(s.transition, 0.60) << s.wheel_id;
    EXPECT_NEAR(s.dip_angle, ks.wheels[0].dip_angle, 0.1e-3) << s.wheel_id << " against S1002";
    EXPECT_GT(d.transition, 0.65) << d.wheel_id;
    EXPECT_GT(d.dip_angle, regular_max) << d.wheel_id;
  }
}

}  // namespace
}  // namespace railcm::geofix
