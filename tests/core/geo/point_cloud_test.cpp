// The point-cloud reader against hostile bytes: a header may promise any count and any type, so
// what it promises must not be allocated or iterated before the bytes are there to back it, a
// list's count must be an integer, and a mutated file (bytes flipped, cut, duplicated, header
// words swapped) either parses to finite points or is refused with a message; never a crash, an
// exception or a hang (run under AddressSanitizer and UndefinedBehaviorSanitizer by scripts/test).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "core/geo/point_cloud.hpp"

namespace railcm::geo {
namespace {

std::string binary_vertices(const std::vector<double>& xyz) {
  std::string s(xyz.size() * sizeof(double), '\0');
  std::memcpy(s.data(), xyz.data(), s.size());
  return s;
}

const std::string kBinaryHeader =
    "ply\nformat binary_little_endian 1.0\nelement vertex COUNT\nproperty double x\n"
    "property double y\nproperty double z\nend_header\n";

std::string with_count(std::string header, const std::string& count) {
  header.replace(header.find("COUNT"), 5, count);
  return header;
}

Status parse(const std::string& bytes, PointCloud& cloud) {
  return parse_point_cloud(bytes, CloudFormat::kAuto, 1.0, cloud);
}

void expect_refused(const std::string& bytes, const std::string& part) {
  PointCloud cloud;
  const Status s = parse(bytes, cloud);
  ASSERT_FALSE(s.ok()) << "accepted " << cloud.size() << " points";
  EXPECT_NE(s.message().find(part), std::string::npos) << "expected \"" << part << "\" in: " << s.message();
  EXPECT_EQ(cloud.size(), 0u);
}

// A header promising 10^11 or 10^18 vertices over 24 bytes of data: the reader must find the
// file short, not try to reserve 2.4 TB first (which throws std::bad_alloc, or under
// AddressSanitizer aborts the process).
TEST(PointCloud, AHugeVertexCountOverFewBytesIsAnErrorNotAnAllocation) {
  const std::string one = binary_vertices({1.0, 2.0, 3.0});
  expect_refused(with_count(kBinaryHeader, "100000000000") + one, "ends in vertex 1 of 100000000000");
  expect_refused(with_count(kBinaryHeader, "1000000000000000000") + one, "ends in vertex 1 of 1000000000000000000");
  std::string ascii = "ply\nformat ascii 1.0\nelement vertex 1000000000000000\nproperty float x\nproperty float y\n"
                      "property float z\nend_header\n1 2 3\n";
  expect_refused(ascii, "ends in vertex 1 of 1000000000000000");
  expect_refused(with_count(kBinaryHeader, "99999999999999999999") + one, "bad element line");
}

// An element with no properties has records of no bytes: any count of them is read at once, and
// the vertices after them still are.
TEST(PointCloud, AnElementWithoutPropertiesTakesNoTimeWhateverItsCount) {
  for (const char* format : {"binary_little_endian", "ascii"}) {
    std::string bytes = std::string("ply\nformat ") + format +
                        " 1.0\nelement nothing 1000000000000000000\nelement vertex 2\n"
                        "property double x\nproperty double y\nproperty double z\nend_header\n";
    bytes += std::string(format) == "ascii" ? std::string("1 2 3\n4 5 6\n") : binary_vertices({1, 2, 3, 4, 5, 6});
    const auto start = std::chrono::steady_clock::now();
    PointCloud cloud;
    const Status s = parse(bytes, cloud);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ASSERT_TRUE(s.ok()) << format << ": " << s.message();
    ASSERT_EQ(cloud.size(), 2u) << format;
    EXPECT_EQ(cloud.z[1], 6.0) << format;
    // A loop over 10^18 empty records would never end; a generous bound for a loaded host.
    EXPECT_LT(seconds, 5.0) << format;
  }
}

// A list's count is a number of items: an integer type. A float count could be NaN or 1e30,
// neither of which is a size.
TEST(PointCloud, AListCountOfAFloatTypeIsRefusedInTheHeader) {
  for (const char* type : {"float", "double", "float32", "float64"}) {
    std::string bytes = "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty double x\nproperty double y\n"
                        "property double z\nelement face 1\nproperty list " +
                        std::string(type) + " int vertex_indices\nend_header\n" + binary_vertices({1, 2, 3});
    const float nan = std::nanf("");
    bytes.append(reinterpret_cast<const char*>(&nan), sizeof nan);
    expect_refused(bytes, "list count type '" + std::string(type) + "' of property 'vertex_indices' is not an integer type");
  }
  expect_refused("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                 "element face 1\nproperty list uchar quaternion vertex_indices\nend_header\n1 2 3\n3 0 0 0\n",
                 "list item type 'quaternion' of property 'vertex_indices' is unknown");
  expect_refused("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                 "element face 1\nproperty list uchar\nend_header\n1 2 3\n",
                 "bad property line 'property list uchar'");
}

// A list whose count runs past the end of the file, with the largest count its type allows.
TEST(PointCloud, AListRunningPastTheEndIsAnError) {
  std::string bytes = "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty double x\nproperty double y\n"
                      "property double z\nelement face 2\nproperty list uint double vertex_indices\nend_header\n" +
                      binary_vertices({1, 2, 3});
  // Faces come after the vertices; the reader stops at the vertices, so this parses ...
  PointCloud cloud;
  ASSERT_TRUE(parse(bytes + std::string(4, '\xff'), cloud).ok());
  // ... and a face element before the vertices is read through, and found short.
  std::string faces_first = "ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uint double idx\n"
                            "element vertex 1\nproperty double x\nproperty double y\nproperty double z\nend_header\n";
  expect_refused(faces_first + std::string(4, '\xff') + binary_vertices({1, 2, 3}), "truncated list in element 'face'");
}

// Mutations of three valid files. Whatever comes out is either an error with a message or a
// cloud of finite points, no more points than bytes.
TEST(PointCloud, MutatedFilesParseOrAreRefusedNeverCrash) {
  PointCloud seed_cloud;
  for (int i = 0; i < 40; ++i) {
    seed_cloud.x.push_back(0.01 * i);
    seed_cloud.y.push_back(-0.05 + 1e-3 * (i % 7));
    seed_cloud.z.push_back(1e-3 * std::sin(0.3 * i));
  }
  std::string with_faces = "ply\nformat binary_little_endian 1.0\ncomment scanner\nelement vertex 3\n"
                           "property float x\nproperty float y\nproperty float z\nproperty uchar red\n"
                           "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  for (int v = 0; v < 3; ++v) {
    const float p[3] = {0.1f * v, -0.2f, 0.3f};
    with_faces.append(reinterpret_cast<const char*>(p), 12);
    with_faces.push_back('\x10');
  }
  with_faces += std::string("\x03\0\0\0\0\x01\0\0\0\x02\0\0\0", 13);
  const std::vector<std::string> seeds = {write_ply(seed_cloud, true), write_ply(seed_cloud, false),
                                          write_xyz(seed_cloud), with_faces};
  const std::vector<std::string> words = {"element", "property", "list", "vertex", "face", "x", "y", "z",
                                          "uchar", "int", "uint", "float", "double", "char", "short", "ushort",
                                          "-1", "0", "4294967295", "9223372036854775807", "1e308", "nan",
                                          "end_header", "format", "ascii", "binary_little_endian", "\n", " "};
  std::mt19937_64 rng(20261220);
  auto below = [&rng](size_t n) { return n == 0 ? size_t(0) : size_t(rng() % n); };
  int parsed = 0, refused = 0;
  for (int iteration = 0; iteration < 20000; ++iteration) {
    std::string bytes = seeds[below(seeds.size())];
    const int mutations = 1 + int(below(4));
    for (int m = 0; m < mutations; ++m) {
      switch (below(6)) {
        case 0:  // flip a byte
          if (!bytes.empty()) bytes[below(bytes.size())] = char(rng());
          break;
        case 1:  // cut
          bytes.resize(below(bytes.size() + 1));
          break;
        case 2: {  // duplicate a piece
          const size_t a = below(bytes.size() + 1), n = below(64);
          bytes.insert(below(bytes.size() + 1), bytes.substr(a, n));
          break;
        }
        case 3:  // insert a header word
          bytes.insert(below(std::min<size_t>(bytes.size(), 200) + 1), words[below(words.size())]);
          break;
        case 4: {  // replace a run of digits (counts, values) by another number
          const size_t at = bytes.find_first_of("0123456789", below(std::min<size_t>(bytes.size(), 200) + 1));
          if (at == std::string::npos) break;
          const size_t end = bytes.find_first_not_of("0123456789", at);
          bytes.replace(at, (end == std::string::npos ? bytes.size() : end) - at, words[16 + below(6)]);
          break;
        }
        default:  // erase a piece
          if (!bytes.empty()) bytes.erase(below(bytes.size()), below(32));
      }
    }
    PointCloud cloud;
    const Status s = parse(bytes, cloud);
    if (!s.ok()) {
      ++refused;
      ASSERT_FALSE(s.message().empty()) << "iteration " << iteration;
      ASSERT_EQ(cloud.size(), 0u) << "iteration " << iteration << ": points left beside the error";
      continue;
    }
    ++parsed;
    ASSERT_GT(cloud.size(), 0u) << "iteration " << iteration;
    ASSERT_LE(cloud.size(), bytes.size()) << "iteration " << iteration;
    ASSERT_EQ(cloud.y.size(), cloud.size());
    ASSERT_EQ(cloud.z.size(), cloud.size());
    for (size_t p = 0; p < cloud.size(); ++p) {
      ASSERT_TRUE(std::isfinite(cloud.x[p]) && std::isfinite(cloud.y[p]) && std::isfinite(cloud.z[p]))
          << "iteration " << iteration << ", point " << p;
    }
  }
  // Both outcomes occur, so the mutations reach past the header checks.
  EXPECT_GT(parsed, 1000);
  EXPECT_GT(refused, 1000);
  std::printf("mutated point clouds: %d parsed, %d refused\n", parsed, refused);
}

}  // namespace
}  // namespace railcm::geo
