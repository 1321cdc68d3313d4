// The scan pipeline against the generator's known surface: scanner-like clouds (rotated up to
// 5 deg about each axis, offset, noise 0.035 mm, outliers, holes >= 5 %) of fixture crossings
// are turned into profiles that must match the generating surface within 0.05 mm RMS where
// the scan covers it; the orientation, nose tip, coverage and errors are checked too.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "core/geo/point_cloud.hpp"
#include "core/geo/scan_pipeline.hpp"
#include "fixtures/geometry/fixture_crossings.hpp"
#include "fixtures/geometry/scan_generator.hpp"

namespace railcm::geo {
namespace {

struct Comparison {
  double rms = 0, max_abs = 0;
  long long samples = 0;
  long long off_surface = 0;  // profile samples where the generator has no surface
};

// Every covered profile sample against the generator's surface at the same track position.
Comparison compare(const CrossingGeometry& g, const CrossingProfiles& p) {
  Comparison c;
  double sum = 0;
  for (int s = 0; s < p.stations(); ++s)
    for (int j = 0; j < p.ny; ++j) {
      const float z = p.z[size_t(s) * size_t(p.ny) + size_t(j)];
      if (std::isnan(z)) continue;
      RailPart part;
      const double truth = crossing_height(g, p.x[size_t(s)], p.y(j), part);
      if (!std::isfinite(truth)) {
        ++c.off_surface;
        continue;
      }
      const double e = double(z) - truth;
      sum += e * e;
      c.max_abs = std::max(c.max_abs, std::abs(e));
      ++c.samples;
    }
  c.rms = c.samples ? std::sqrt(sum / double(c.samples)) : INFINITY;
  return c;
}

void run(const std::string& id, double x_end, double rms_limit) {
  geofix::FixtureCrossing f;
  ASSERT_TRUE(geofix::find_fixture_crossing(id, f).ok());
  if (x_end > 0) f.scan.x_end = x_end;  // a shorter scan keeps the sanitizer run short
  geofix::GeneratedScan scan;
  ASSERT_TRUE(geofix::generate_scan(f.geometry, f.scan, scan).ok());
  ScanResult r;
  const Status s = process_scan(scan.cloud, ScanOptions(), r);
  ASSERT_TRUE(s.ok()) << s.message();
  const Comparison c = compare(f.geometry, r.profiles);
  std::printf("%s: %zu points, %lld outliers removed (%lld generated), holes %.1f %%, coverage %.3f, ratio 1:%.2f, "
              "%d stations %.2f..%.2f m, RMS %.4f mm, max %.3f mm over %lld samples (%lld off the surface)\n",
              id.c_str(), scan.cloud.size(), r.outliers, scan.outliers, 100 * scan.hole_fraction, r.coverage,
              r.crossing_ratio, r.profiles.stations(), r.profiles.x.front(), r.profiles.x.back(), 1e3 * c.rms,
              1e3 * c.max_abs, c.samples, c.off_surface);
  EXPECT_LT(c.rms, rms_limit) << "profiles vs generator surface, m";
  EXPECT_LT(double(c.off_surface), 1e-3 * double(c.samples)) << "profile samples where there is no surface";
  // Holes stay holes: the coverage reported is what the generator left uncovered, holes that
  // reach a profile's end included. (Within 2 %: the generator's share is over the whole scanned
  // area, the estimate over the profiled stations, and the nearest-point grid bridges up to
  // max_gap at every hole's rim. Counting a profile only between its own first and last samples
  // with data read 5.3 % high on the HO 22A scan below.)
  EXPECT_NEAR(r.coverage, 1.0 - scan.hole_fraction, 0.02);
  EXPECT_GT(r.outliers, scan.outliers * 9 / 10) << "the generated outliers are removed";
  EXPECT_LT(r.outliers, long(scan.cloud.size()) / 100) << "hardly any surface point is taken for an outlier";
  // Every profile starts where the scan does (within the 20 mm smoothing window) and ends likewise.
  EXPECT_NEAR(r.profiles.x.front(), f.scan.x_begin, 0.03);
  EXPECT_NEAR(r.profiles.x.back(), f.scan.x_end, 0.03);
  for (int k = 0; k < r.profiles.stations(); ++k) {
    const double split = r.profiles.split_y[size_t(k)];
    const double x = r.profiles.x[size_t(k)];
    if (x < 0) {
      EXPECT_TRUE(std::isnan(split)) << "no nose before the tip, x = " << x;
    } else {
      // The split lies in the flangeway: between the nose's diagonal edge and the wing rail.
      const double edge = f.geometry.gauge_line_y + nose_width(f.geometry, x);
      EXPECT_GT(split, edge) << "x = " << x;
      EXPECT_LT(split, edge + f.geometry.flangeway) << "x = " << x;
    }
  }
  // The recovered transform agrees with the generator's: rows of R as unit vectors.
  for (int i = 0; i < 3; ++i) {
    double dot = 0;
    for (int k = 0; k < 3; ++k) dot += r.rotation[size_t(i * 3 + k)] * scan.rotation[size_t(i * 3 + k)];
    EXPECT_GT(dot, std::cos(1e-3)) << "track axis " << i << " off by more than 1 mrad";
  }
  // The track origin found, in the true track frame: within 1 mm along, 0.2 mm across and up.
  double offset[3];
  for (int i = 0; i < 3; ++i) {
    offset[i] = 0;
    for (int k = 0; k < 3; ++k) offset[i] += scan.rotation[size_t(i * 3 + k)] * (r.origin[size_t(k)] - scan.origin[size_t(k)]);
  }
  std::printf("origin offset in the track frame: %.4f %.4f %.4f mm\n", 1e3 * offset[0], 1e3 * offset[1], 1e3 * offset[2]);
  EXPECT_NEAR(offset[0], 0.0, 1e-3);
  EXPECT_NEAR(offset[1], 0.0, 0.2e-3);
  EXPECT_NEAR(offset[2], 0.0, 0.2e-3);
  EXPECT_NEAR(r.crossing_ratio, f.geometry.angle_ratio, 0.5);
  EXPECT_GT(scan.hole_fraction, 0.05);
}

TEST(ScanPipeline, NominalMatchesTheGeneratorSurface) { run("NOMINAL", -1, 0.05e-3); }
TEST(ScanPipeline, SeverelyDegradedMatchesTheGeneratorSurface) { run("VAD 131", -1, 0.05e-3); }
// HO 22A's scan cut at 0.90 m (an earlier extent of the fixture), before the nose reaches the
// top of rail (1.160 m): behind
// the tip only the wing rail is at ToR and the lowered nose top, itself nearly a plane, covers
// much of the scan. A trimmed fit around a height quantile took a plane between the two (15 mrad
// of roll, 0.70 mm RMS) and the gauge corner at ToR was found over 0.1 m only.
TEST(ScanPipeline, NoseBelowTopOfRailOverTheWholeScanMatchesTheGeneratorSurface) { run("HO 22A", 0.90, 0.05e-3); }

// The same cloud through binary PLY, ASCII PLY and XYZ gives the same points.
TEST(ScanPipeline, PlyAndXyzRoundTrip) {
  PointCloud cloud;
  for (int i = 0; i < 2000; ++i) {
    cloud.x.push_back(0.1 + 1e-3 * i);
    cloud.y.push_back(-0.05 + 1e-5 * (i % 97));
    cloud.z.push_back(2e-3 * std::sin(0.01 * i));
  }
  for (int kind = 0; kind < 3; ++kind) {
    const std::string bytes = kind == 0 ? write_ply(cloud, true) : kind == 1 ? write_ply(cloud, false) : write_xyz(cloud);
    PointCloud back;
    const Status s = parse_point_cloud(bytes, CloudFormat::kAuto, 1.0, back);
    ASSERT_TRUE(s.ok()) << s.message();
    ASSERT_EQ(back.size(), cloud.size());
    const double tol = kind == 0 ? 0.0 : 1e-9;
    for (size_t p = 0; p < cloud.size(); ++p) {
      EXPECT_NEAR(back.x[p], cloud.x[p], tol);
      EXPECT_NEAR(back.y[p], cloud.y[p], tol);
      EXPECT_NEAR(back.z[p], cloud.z[p], tol);
    }
  }
  // mm scale, a float32 binary PLY with an extra property and a face element.
  std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                    "property float z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const float v[2][3] = {{1.5f, -2.0f, 3.25f}, {4.0f, 5.0f, -6.5f}};
  for (const auto& p : v) {
    ply.append(reinterpret_cast<const char*>(p), 12);
    ply.push_back('\x7f');
  }
  ply += std::string("\x03\0\0\0\0\x01\0\0\0\x02\0\0\0", 13);
  PointCloud mm;
  const Status s = parse_point_cloud(ply, CloudFormat::kAuto, 1e-3, mm);
  ASSERT_TRUE(s.ok()) << s.message();
  ASSERT_EQ(mm.size(), 2u);
  EXPECT_DOUBLE_EQ(mm.z[0], 3.25e-3);
  EXPECT_DOUBLE_EQ(mm.x[1], 4e-3);
}

void expect_error(const std::string& bytes, const std::string& part) {
  PointCloud cloud;
  const Status s = parse_point_cloud(bytes, CloudFormat::kAuto, 1.0, cloud);
  ASSERT_FALSE(s.ok()) << "accepted: " << bytes.substr(0, 40);
  EXPECT_NE(s.message().find(part), std::string::npos) << "expected \"" << part << "\" in: " << s.message();
}

TEST(ScanPipeline, WrongFormatsAreClearErrors) {
  expect_error("", "no points");
  expect_error("# only a comment\n\n", "no points");
  expect_error("1 2 3\n4 five 6\n", "XYZ line 2");
  expect_error(std::string("\x89PNG\r\n\x1a\n\0\0", 10), "binary");
  expect_error("ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float x\nend_header\n", "binary_big_endian");
  expect_error("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n",
               "ends in vertex 1");
  expect_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n", "lacks x, y or z");
  expect_error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n1 2 3\n", "unknown header line");
}

TEST(ScanPipeline, NoCrossingIsAClearError) {
  ScanResult r;
  EXPECT_NE(process_scan(PointCloud(), ScanOptions(), r).message().find("no points"), std::string::npos);
  // A flat plate 1 m x 0.1 m sampled like a scan: a surface, but no nose, no flangeway.
  PointCloud plate;
  for (int i = 0; i < 1000; ++i)
    for (int j = 0; j < 200; ++j) {
      plate.x.push_back(1e-3 * i);
      plate.y.push_back(5e-4 * j + 1e-4 * (i % 3));
      plate.z.push_back(1e-5 * ((i * 7 + j * 13) % 5));
    }
  const Status s = process_scan(plate, ScanOptions(), r);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("no recognisable crossing"), std::string::npos) << "plate: " << s.message();
  // Too few points.
  PointCloud few;
  for (int i = 0; i < 500; ++i) {
    few.x.push_back(i * 1e-3);
    few.y.push_back(0);
    few.z.push_back(0);
  }
  EXPECT_NE(process_scan(few, ScanOptions(), r).message().find("needs at least"), std::string::npos);
}

// Finite but absurd coordinates: a cluster of points 1e300 m away (not outliers: they are each
// other's neighbours), or a second patch 500 m away. A clear error, before any sum of squares
// overflows (under UndefinedBehaviorSanitizer the outlier search's cell index overflowed too).
TEST(ScanPipeline, PointsFarApartAreAClearError) {
  PointCloud plate;
  for (int i = 0; i < 1000; ++i)
    for (int j = 0; j < 20; ++j) {
      plate.x.push_back(1e-3 * i);
      plate.y.push_back(5e-3 * j);
      plate.z.push_back(0);
    }
  for (const double far : {1e300, -1e300, 1e9}) {
    PointCloud cloud = plate;
    for (int k = 0; k < 10; ++k) {
      cloud.x.push_back(far);
      cloud.y.push_back(1e-4 * k);
      cloud.z.push_back(far);
    }
    ScanResult r;
    const Status s = process_scan(cloud, ScanOptions(), r);
    ASSERT_FALSE(s.ok()) << far;
    EXPECT_NE(s.message().find("the points span"), std::string::npos) << far << ": " << s.message();
    EXPECT_NE(s.message().find("wrong unit, or stray points"), std::string::npos) << s.message();
  }
  // Two dense patches 500 m apart across the scanner's y axis.
  PointCloud two = plate;
  for (size_t p = 0; p < plate.size(); ++p) {
    two.x.push_back(plate.x[p]);
    two.y.push_back(plate.y[p] + 500.0);
    two.z.push_back(plate.z[p]);
  }
  ScanResult r;
  const Status s = process_scan(two, ScanOptions(), r);
  EXPECT_NE(s.message().find("the points span 500.095 m along the scanner's y axis"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace railcm::geo
