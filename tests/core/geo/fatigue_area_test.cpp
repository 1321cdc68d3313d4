#include <gtest/gtest.h>

#include "core/geo/fatigue_area.hpp"

namespace railcm::geo {
namespace {

// Against a brute-force search over every interval between two transitions.
TEST(FatigueArea, ShortestIntervalHoldingTheShare) {
  const std::vector<double> t = {0.31, 0.12, 0.29, 0.33, 0.30, 0.6, 0.28, 0.32, 0.15, 0.34};
  for (double share : {0.1, 0.5, 0.7, 0.9, 1.0}) {
    FatigueArea a;
    ASSERT_TRUE(fatigue_area(t, share, a).ok());
    double best = 1e9;
    for (double lo : t)
      for (double hi : t) {
        if (hi < lo) continue;
        int inside = 0;
        for (double v : t) inside += v >= lo && v <= hi;
        if (inside >= share * double(t.size()) - 1e-9) best = std::min(best, hi - lo);
      }
    EXPECT_NEAR(a.length(), best, 1e-12) << "share " << share;
    EXPECT_GE(a.inside, int(share * t.size() - 1e-9));
    EXPECT_EQ(a.total, 10);
  }
  FatigueArea a;
  ASSERT_TRUE(fatigue_area(t, 0.7, a).ok());
  EXPECT_DOUBLE_EQ(a.x_from, 0.28);
  EXPECT_DOUBLE_EQ(a.x_to, 0.34);
  EXPECT_FALSE(fatigue_area({}, 0.9, a).ok());
  EXPECT_FALSE(fatigue_area(t, 0.0, a).ok());
}

}  // namespace
}  // namespace railcm::geo
