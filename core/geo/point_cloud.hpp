// Point clouds as 3D scanners export them: ASCII XYZ (one point a line, x y z first, separated
// by spaces, tabs, commas or semicolons; '#' comments; extra columns ignored) and PLY (format
// ascii 1.0 or binary_little_endian 1.0; the vertex element's x, y, z properties of any numeric
// type, other properties and elements skipped). Units: as stored; `scale` converts to m.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/status.hpp"

namespace railcm::geo {

struct PointCloud {
  std::vector<double> x, y, z;
  size_t size() const { return x.size(); }
};

enum class CloudFormat { kAuto, kXyz, kPlyAscii, kPlyBinary };

// Parses a file's bytes; kAuto tells PLY by its "ply" magic line, else reads XYZ. Errors name
// the line or the header field that is wrong; a file with no point is an error.
Status parse_point_cloud(std::string_view bytes, CloudFormat format, double scale, PointCloud& out);

// Reads and parses a file (errors name the path).
// The largest scan file read: about 8 million points as text, more than a crossing panel's
// scan holds; the bound is checked before anything is read (core/io/bounded_file.hpp).
inline constexpr size_t kMaxScanFileBytes = size_t{256} << 20;
Status read_point_cloud(const std::string& path, CloudFormat format, double scale, PointCloud& out);

// Writers (for the fixture generator and round-trip tests); units as given.
std::string write_xyz(const PointCloud& cloud);
std::string write_ply(const PointCloud& cloud, bool binary);

}  // namespace railcm::geo
