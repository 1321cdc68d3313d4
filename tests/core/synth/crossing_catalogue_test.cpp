// fixtures/crossings.csv and fixtures/synth/crossing_condition.csv against the paper's Table 1
// and section 7, and the loader's errors.
#include "fixtures/synth/crossing_catalogue.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>

namespace railcm::synth {
namespace {

std::string catalogue_path() {
  // tests/core/synth/<this file> -> fixtures/crossings.csv
  return (std::filesystem::path(__FILE__).parent_path() / "../../../fixtures/crossings.csv").string();
}

TEST(CrossingCatalogue, HoldsThePapersSixPanels) {
  std::vector<CrossingFixture> cs;
  const Status st = load_crossings(catalogue_path(), cs);
  ASSERT_TRUE(st.ok()) << st.message();
  ASSERT_EQ(cs.size(), 6u);
  struct Row { const char* name; const char* location; const char* design; const char* direction;
               int year; double kmh; };
  // Table 1 (design, direction, installation) and section 7 (line speeds).
  const std::map<std::string, Row> table = {
      {"HO 21B", {"HO 21B", "Höör", "EV-60E", "trailing", 2014, 160}},
      {"HO 22A", {"HO 22A", "Höör", "EV-60E", "facing", 2014, 190}},
      {"SG 21A", {"SG 21A", "Stehag", "UIC60", "facing", 2018, 160}},
      {"SG 21B", {"SG 21B", "Stehag", "UIC60", "facing", 2012, 160}},
      {"VAD 102", {"VAD 102", "Vätteryd", "UIC60", "trailing", 2014, 190}},
      {"VAD 131", {"VAD 131", "Vätteryd", "UIC60", "facing", 2014, 130}},
  };
  std::map<std::string, double> degradation;
  for (const auto& c : cs) {
    ASSERT_EQ(table.count(c.name), 1u) << c.name;
    const Row& r = table.at(c.name);
    EXPECT_EQ(c.location, r.location);
    EXPECT_EQ(c.design, r.design);
    EXPECT_EQ(c.direction, r.direction) << c.name;
    EXPECT_EQ(c.installed_year, r.year) << c.name;
    EXPECT_NEAR(c.line_speed_mps, r.kmh / 3.6, 1e-3) << c.name;
    EXPECT_EQ(c.ratio, "1:18.5");
    EXPECT_EQ(c.radius_m, 1200);
    EXPECT_EQ(c.support, c.design == "EV-60E" ? "soft" : "stiff");
    EXPECT_EQ(c.fs_hz, 2000);
    EXPECT_TRUE(c.sensor_range_g == 50 || c.sensor_range_g == 100);
    EXPECT_GT(c.sensor_offset_m, 0);
    EXPECT_LT(c.sensor_offset_m, 1.2);
    degradation[c.name] = c.degradation;
  }
  EXPECT_EQ(table.size(), degradation.size());
  // The paper: VAD 131 worst by far, VAD 102 moderate, HO 22A hardly changed.
  for (const auto& [name, d] : degradation) {
    if (name != "VAD 131") {
      EXPECT_LE(2 * d, degradation["VAD 131"]) << name << ": VAD 131 at least twice as degraded";
    }
    if (name != "VAD 131" && name != "VAD 102") {
      EXPECT_LT(d, degradation["VAD 102"]) << name;
    }
    if (name != "HO 22A") {
      EXPECT_GT(d, degradation["HO 22A"]) << name;
    }
  }
  EXPECT_EQ(std::find_if(cs.begin(), cs.end(), [](const auto& c) { return c.name == "VAD 131"; })
                ->sensor_range_g, 100);
  // The sensor positions differ from site to site.
  for (size_t i = 0; i < cs.size(); ++i)
    for (size_t j = i + 1; j < cs.size(); ++j) EXPECT_NE(cs[i].sensor_offset_m, cs[j].sensor_offset_m);
}

TEST(CrossingCatalogue, ErrorsNameTheLineAndColumn) {
  const std::string header =
      "crossing_id,location,name,design,ratio,direction,radius,installed_year,sensor_range_g,"
      "fs,sensor_offset,line_speed\n";
  std::vector<CrossingFixture> cs;
  Status st = parse_crossings("id,name\n", "x.csv", cs);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("x.csv:1: header"), std::string::npos) << st.message();
  st = parse_crossings(header + "A,L,N,UIC60,1:18.5,facing,1200,2014,100,2000,0.5,fast\n", "x.csv", cs);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("x.csv:2: line_speed = 'fast'"), std::string::npos) << st.message();
  st = parse_crossings(header + "A,L,N,UIC60,1:18.5,sideways,1200,2014,100,2000,0.5,40\n", "x.csv", cs);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("direction"), std::string::npos) << st.message();
  st = parse_crossings(header + "A,L,N,UIC60,1:18.5,facing,1200,2014,100,2000,0.5,40,1,stiff\n", "x.csv", cs);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("14 fields"), std::string::npos) << st.message();
  st = parse_crossings(header + "A,L,N,S49,1:18.5,facing,1200,2014,100,2000,0.5,40\n", "x.csv", cs);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("x.csv:2: design = 'S49' is not EV-60E or UIC60"), std::string::npos) << st.message();
  st = parse_crossings(header + "A,L,N,UIC60,1:18.5,facing,1200,2014,100,2000,0.5,40\r\n"
                                "B,L,N,EV-60E,1:18.5,facing,1200,2014,100,2000,0.5,40\n", "x.csv", cs);
  ASSERT_TRUE(st.ok()) << st.message();
  ASSERT_EQ(cs.size(), 2u);
  EXPECT_EQ(cs[0].support, "stiff");
  EXPECT_EQ(cs[1].support, "soft");
  // The condition file: one row per crossing, no other.
  st = parse_crossing_condition("crossing_id,degradation\nA,0.5\n", "c.csv", cs);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("c.csv: no row for crossing 'B'"), std::string::npos) << st.message();
  st = parse_crossing_condition("crossing_id,degradation\nA,0.5\nB,0.1\nC,1\n", "c.csv", cs);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("c.csv:4: crossing_id = 'C' is not among the crossings"), std::string::npos)
      << st.message();
  st = parse_crossing_condition("crossing_id,degradation\nA,-1\nB,0.1\n", "c.csv", cs);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("c.csv:2: degradation = '-1' is not a number from 0"), std::string::npos)
      << st.message();
  st = parse_crossing_condition("crossing_id,degradation\nB,0.25\nA,0.5\n", "c.csv", cs);
  ASSERT_TRUE(st.ok()) << st.message();
  EXPECT_EQ(cs[0].degradation, 0.5);
  EXPECT_EQ(cs[1].degradation, 0.25);
  EXPECT_FALSE(load_crossings("/nonexistent/crossings.csv", cs).ok());
  // A crossings file without its condition file beside it is refused, naming that file.
  st = load_crossings(catalogue_path(), cs, "/nonexistent/crossing_condition.csv");
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("/nonexistent/crossing_condition.csv"), std::string::npos) << st.message();
  EXPECT_EQ(condition_path_for("fixtures/crossings.csv"), "fixtures/synth/crossing_condition.csv");
  EXPECT_EQ(condition_path_for("crossings.csv"), "synth/crossing_condition.csv");
}

}  // namespace
}  // namespace railcm::synth
