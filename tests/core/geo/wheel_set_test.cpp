#include "core/geo/wheel_set.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace railcm::geo {
namespace {

class WheelSetTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(make_wheel_set(1e-4, set_).ok()); }
  std::vector<NamedWheelProfile> set_;
};

TEST_F(WheelSetTest, NineteenProfilesInTheDocumentedOrder) {
  ASSERT_EQ(set_.size(), 19u);
  EXPECT_EQ(set_[0].id, "S1002");
  EXPECT_EQ(set_[1].id, "WORN01");
  EXPECT_EQ(set_[15].id, "WORN15");
  EXPECT_EQ(set_[18].id, "HOLLOW3");
  int worn = 0, hollow = 0;
  for (const auto& w : set_) {
    worn += w.kind == WheelKind::kWorn;
    hollow += w.kind == WheelKind::kHollow;
  }
  EXPECT_EQ(worn, 15);
  EXPECT_EQ(hollow, 3);
}

TEST_F(WheelSetTest, WornConeAnglesSpreadUniformly) {
  const double step = (kWornPhiMax - kWornPhiMin) / 14.0;
  for (int k = 0; k < 15; ++k) {
    double phi = 0.0;
    ASSERT_TRUE(cone_angle(set_[1 + k].profile, phi).ok());
    EXPECT_NEAR(phi, kWornPhiMin + k * step, 1e-6) << set_[1 + k].id;
    if (k > 0) {
      double prev = 0.0;
      ASSERT_TRUE(cone_angle(set_[k].profile, prev).ok());
      EXPECT_NEAR(phi - prev, step, 1e-6) << set_[1 + k].id;
    }
  }
}

TEST_F(WheelSetTest, WearOnlyRemovesMaterialAndIsContinuous) {
  const WheelProfile& s1002 = set_[0].profile;
  for (const auto& w : set_) {
    ASSERT_EQ(w.profile.y.size(), s1002.y.size());
    double max_step = 0.0, max_removed = 0.0;
    for (size_t i = 0; i < s1002.y.size(); ++i) max_removed = std::max(max_removed, s1002.z[i] - w.profile.z[i]);
    for (size_t i = 0; i < s1002.y.size(); ++i) {
      const double removed = s1002.z[i] - w.profile.z[i];
      EXPECT_GE(removed, -1e-15) << w.id << " adds material at y = " << s1002.y[i];
      EXPECT_LE(removed, 0.0035) << w.id << " at y = " << s1002.y[i];
      if (i > 0) {
        const double prev = s1002.z[i - 1] - w.profile.z[i - 1];
        max_step = std::max(max_step, std::abs(removed - prev));
      }
    }
    // No jumps: a raised-cosine taper over 10 mm of a removal up to max_removed, plus a linear
    // part of slope |phi change| <= 0.03, moves at most this much per 0.1 mm step.
    const double slope_bound = 3.14159265 / (2 * 0.010) * max_removed + 0.03;
    EXPECT_LE(max_step, 1e-4 * slope_bound) << w.id;
    double flange = 0.0;
    ASSERT_TRUE(flange_height(w.profile, flange).ok());
    EXPECT_GE(flange, 0.028 - 1e-9) << w.id;  // the flange is kept (it grows as the tread wears)
    EXPECT_LT(flange, 0.0325) << w.id;
  }
}

// Concave tread: z falls from the flange root and rises again towards the field side (a false
// flange), so somewhere z'' > 0 (negative curvature of the running surface seen from the rail),
// beyond the slight concavity S1002 itself has near the taping line; S1002 has no false flange.
void tread_shape(const WheelProfile& p, double& false_flange, double& max_zpp) {
  double z_min = 1e9;
  false_flange = 0.0;
  max_zpp = -1e9;
  for (double y = -0.010; y <= 0.060; y += 0.001) {
    z_min = std::min(z_min, p.z_at(y));
    false_flange = std::max(false_flange, p.z_at(y) - z_min);
    max_zpp = std::max(max_zpp, (p.z_at(y + 0.002) - 2 * p.z_at(y) + p.z_at(y - 0.002)) / (0.002 * 0.002));
  }
}

TEST_F(WheelSetTest, HollowWornTreadsAreConcave) {
  double rise0 = 0.0, zpp0 = 0.0;
  tread_shape(set_[0].profile, rise0, zpp0);
  EXPECT_EQ(rise0, 0.0);
  for (int k = 16; k < 19; ++k) {
    double rise = 0.0, zpp = 0.0;
    tread_shape(set_[k].profile, rise, zpp);
    EXPECT_GT(rise, 1e-4) << set_[k].id << ": false flange rises " << rise << " m";
    EXPECT_GT(zpp, zpp0 + 2.0) << set_[k].id << ": max z'' " << zpp << " /m vs S1002 " << zpp0 << " /m";
  }
}

// Regularly worn treads keep no raised field-side edge: a false flange is what makes a profile
// hollow-worn (docs/geometry.md, "The worn wheels' field-side edge"). From the outer cone
// reference point (+55 mm) to the field-side face z never rises above its lowest value so far.
// (Nearer the taping line the flattest treads do rise a little: S1002's own slight concavity.)
TEST_F(WheelSetTest, RegularlyWornTreadsHaveNoFalseFlange) {
  for (int k = 1; k <= 15; ++k) {
    const WheelProfile& p = set_[k].profile;
    double z_min = 1e9, rise = 0.0, at = 0.0;
    for (size_t i = 0; i < p.y.size(); ++i) {
      if (p.y[i] < kConeFieldY - 1e-12) continue;
      z_min = std::min(z_min, p.z[i]);
      if (p.z[i] - z_min > rise) rise = p.z[i] - z_min, at = p.y[i];
    }
    EXPECT_LE(rise, 1e-9) << set_[k].id << " rises " << rise << " m towards the field side, at y = " << at << " m";
  }
}

// The groove is a raised cosine about its centre: full depth there, half at half its half
// width, nothing from its edges on; the stored set is the default grooves.
TEST(WheelSet, HollowWearIsARaisedCosineAboutItsCentre) {
  EXPECT_DOUBLE_EQ(hollow_wear(-0.010, 0.003, -0.010, 0.050), 0.003);
  EXPECT_NEAR(hollow_wear(0.015, 0.003, -0.010, 0.050), 0.0015, 1e-15);
  EXPECT_NEAR(hollow_wear(-0.035, 0.003, -0.010, 0.050), 0.0015, 1e-15);
  EXPECT_EQ(hollow_wear(0.040, 0.003, -0.010, 0.050), 0.0);
  EXPECT_EQ(hollow_wear(-0.061, 0.003, -0.010, 0.050), 0.0);
  EXPECT_DOUBLE_EQ(hollow_wear(0.020, 0.002), 0.001);  // defaults: taping line, +-40 mm
  std::vector<NamedWheelProfile> stored, deeper;
  ASSERT_TRUE(make_wheel_set(2e-4, stored).ok());
  ASSERT_TRUE(make_wheel_set(2e-4, deeper, HollowGrooves{{0.0031, 0.0035, 0.0039}, -0.010, 0.050}).ok());
  for (int k = 0; k < 16; ++k) EXPECT_EQ(stored[k].profile.z, deeper[k].profile.z) << stored[k].id;
  for (int k = 16; k < 19; ++k) {
    const WheelProfile& p = stored[k].profile;
    for (size_t i = 0; i < p.y.size(); ++i) {
      ASSERT_NEAR(p.z[i], stored[0].profile.z[i] - hollow_wear(p.y[i], kHollowDepths[k - 16]), 1e-15) << stored[k].id;
      ASSERT_NEAR(deeper[k].profile.z[i], stored[0].profile.z[i] - hollow_wear(p.y[i], 0.0031 + 0.0004 * (k - 16), -0.010, 0.050),
                  1e-15) << deeper[k].id;
    }
  }
}

TEST(WheelSet, Deterministic) {
  std::vector<NamedWheelProfile> a, b;
  ASSERT_TRUE(make_wheel_set(2e-4, a).ok());
  ASSERT_TRUE(make_wheel_set(2e-4, b).ok());
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].profile.z, b[i].profile.z);
}

}  // namespace
}  // namespace railcm::geo
