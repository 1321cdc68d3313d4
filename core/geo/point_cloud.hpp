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
Status read_point_cloud(const std::string& path, CloudFormat format, double scale, PointCloud& out);

// Writers (for the fixture generator and round-trip tests); units as given.
std::string write_xyz(const PointCloud& cloud);
std::string write_ply(const PointCloud& cloud, bool binary);

}  // namespace railcm::geo
