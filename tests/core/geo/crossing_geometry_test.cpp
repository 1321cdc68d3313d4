#include "core/geo/crossing_geometry.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace railcm::geo {
namespace {

TEST(CrossingGeometry, NominalNumbersShapeTheSurface) {
  const CrossingGeometry g;
  ASSERT_TRUE(g.validate().ok());
  RailPart part;
  // Nose 12 mm wide at the tip, widening 1:18.5.
  EXPECT_NEAR(nose_width(g, 0.0), 0.012, 1e-15);
  EXPECT_NEAR(nose_width(g, 0.37), 0.012 + 0.02, 1e-12);
  // Nose top 6 mm below the top of rail at the tip, at the top of rail from width 74.7 mm on:
  // its centre line, far enough from both rounded edges, shows the top directly.
  const double x_full = (0.0747 - 0.012) * 18.5;
  EXPECT_NEAR(g.nose_full_height_x(), x_full, 1e-12);
  EXPECT_NEAR(crossing_height(g, x_full + 0.1, -0.0325 + 0.5 * nose_width(g, x_full + 0.1), part), 0.0, 1e-12);
  EXPECT_EQ(part, RailPart::kNose);
  const double x_half = 0.5 * x_full;  // ramp midway: 3 mm down; centre 13 mm + from the edges
  const double centre_y = -0.0325 + 0.5 * nose_width(g, x_half);
  ASSERT_GT(0.5 * nose_width(g, x_half), 0.013);
  EXPECT_NEAR(crossing_height(g, x_half, centre_y, part), -0.003, 1e-12);
  // Edge rounding: 13 mm below the top at the running edge.
  EXPECT_NEAR(crossing_height(g, x_full + 0.1, -0.0325, part), -0.013, 1e-12);
  // Wing rail: at the top of rail; its gauge edge a flangeway beyond the nose's diagonal edge.
  const double x = 0.3;
  const double edge = -0.0325 + nose_width(g, x) + 0.041;
  EXPECT_NEAR(crossing_height(g, x, edge + 0.02, part), 0.0, 1e-12);
  EXPECT_EQ(part, RailPart::kWing);
  EXPECT_NEAR(crossing_height(g, x, edge, part), -0.013, 1e-12);
  // The flangeway is empty.
  EXPECT_TRUE(std::isnan(crossing_height(g, x, edge - 0.02, part)));
  EXPECT_EQ(part, RailPart::kNone);
  // Knuckle: the wing rail edge is on the gauge line up to it, continuous there.
  EXPECT_NEAR(g.knuckle_x(), -(0.012 + 0.041) * 18.5, 1e-12);
  EXPECT_NEAR(crossing_height(g, g.knuckle_x() - 0.1, -0.0325 + 0.02, part), 0.0, 1e-12);
  EXPECT_EQ(part, RailPart::kWing);
  // No nose before the tip.
  crossing_height(g, -0.01, -0.0325 + 0.005, part);
  EXPECT_NE(part, RailPart::kNose);
}

TEST(CrossingGeometry, DegradationKnobsChangeHeightsAsDocumented) {
  CrossingGeometry g;
  g.dip_depth = 0.002;
  g.dip_centre = 0.2;
  g.nose_wear_depth = 0.001;
  g.nose_wear_centre = 0.7;
  g.wing_wear_depth = 0.0005;
  g.wing_wear_centre = 0.0;
  RailPart part;
  const CrossingGeometry nominal;
  RailPart p0;
  // At the dip centre on the wing rail: dip plus the wing wear's raised cosine there.
  const double y_wing = -0.0325 + nose_width(g, 0.2) + 0.041 + 0.03;
  const double wing_wear = 0.0005 * 0.5 * (1 + std::cos(M_PI * 0.2 / 0.4));
  EXPECT_NEAR(crossing_height(g, 0.2, y_wing, part) - crossing_height(nominal, 0.2, y_wing, p0), -0.002 - wing_wear, 1e-12);
  // Nose wear at its centre (0.7 m, where the dip is down to its raised-cosine value).
  const double y_nose = -0.0325 + 0.5 * nose_width(g, 0.7);
  const double dip = 0.002 * 0.5 * (1 + std::cos(M_PI * 0.5 / 1.0));
  EXPECT_NEAR(crossing_height(g, 0.7, y_nose, part) - crossing_height(nominal, 0.7, y_nose, p0), -0.001 - dip, 1e-12);
  // Waviness: sinusoid amplitude in the middle of its range.
  CrossingGeometry w;
  w.waviness_amplitude = 1e-4;
  w.waviness_wavelength = 0.08;
  w.waviness_start = -0.3;
  w.waviness_end = 0.8;
  const double xq = -0.3 + 0.08 * 5.25;  // a crest
  const double yq = -0.0325 + nose_width(w, xq) + 0.041 + 0.03;
  EXPECT_NEAR(crossing_height(w, xq, yq, part) - crossing_height(nominal, xq, yq, p0), 1e-4, 1e-12);
}

TEST(CrossingGeometry, NoseBatterLowersOnlyTheNoseTopWithinItsZone) {
  CrossingGeometry g;
  g.nose_batter_depth = 0.001;
  g.nose_batter_centre = 0.265;
  g.nose_batter_half_length = 0.135;
  const CrossingGeometry nominal;
  RailPart part, p0;
  auto nose_change = [&](double x) {
    const double y = -0.0325 + 0.5 * nose_width(g, x);
    const double z = crossing_height(g, x, y, part) - crossing_height(nominal, x, y, p0);
    EXPECT_EQ(part, RailPart::kNose) << x;
    return z;
  };
  EXPECT_NEAR(nose_change(0.265), -0.001, 1e-12);
  // Raised cosine: half depth midway to either end, nothing at and beyond the ends.
  EXPECT_NEAR(nose_change(0.265 + 0.0675), -0.0005, 1e-12);
  EXPECT_NEAR(nose_change(0.265 - 0.0675), -0.0005, 1e-12);
  EXPECT_EQ(nose_change(0.40), 0.0);
  EXPECT_EQ(nose_change(0.10), 0.0);
  EXPECT_EQ(nose_change(0.50), 0.0);
  // The wing rail beside the batter is untouched.
  const double y_wing = -0.0325 + nose_width(g, 0.265) + 0.041 + 0.03;
  EXPECT_EQ(crossing_height(g, 0.265, y_wing, part), crossing_height(nominal, 0.265, y_wing, p0));
  EXPECT_EQ(part, RailPart::kWing);
  g.nose_batter_half_length = 0.0;
  const Status s = g.validate();
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("nose_batter_half_length = 0"), std::string::npos) << s.message();
}

TEST(CrossingGeometry, ErrorsNameTheParameter) {
  CrossingGeometry g;
  g.angle_ratio = -1;
  Status s = g.validate();
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("angle_ratio = -1"), std::string::npos) << s.message();
  g = CrossingGeometry();
  g.nose_full_width = 0.01;
  EXPECT_FALSE(g.validate().ok());
  RunningSurface out;
  EXPECT_FALSE(make_running_surface(CrossingGeometry(), 0.0, -1.0, 0.001, -0.07, 0.07, 0.001, out).ok());
  ASSERT_TRUE(make_running_surface(CrossingGeometry(), -0.1, 0.1, 0.002, -0.07, 0.07, 0.001, out).ok());
  EXPECT_EQ(out.nx, 101);
  EXPECT_EQ(out.ny, 141);
  EXPECT_TRUE(out.validate().ok());
}

}  // namespace
}  // namespace railcm::geo
