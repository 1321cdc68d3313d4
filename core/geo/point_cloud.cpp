#include "core/geo/point_cloud.hpp"

#include "core/io/bounded_file.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/format.hpp"

namespace railcm::geo {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == ',' || c == ';'; }

// Next whitespace-separated token of `line` from `pos`; empty at the end.
std::string_view next_token(std::string_view line, size_t& pos) {
  while (pos < line.size() && is_space(line[pos])) ++pos;
  const size_t start = pos;
  while (pos < line.size() && !is_space(line[pos])) ++pos;
  return line.substr(start, pos - start);
}

bool to_double(std::string_view token, double& v) {
  if (token.empty()) return false;
  if (token.front() == '+') token.remove_prefix(1);
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
  return ec == std::errc() && end == token.data() + token.size() && std::isfinite(v);
}

Status parse_xyz(std::string_view bytes, double scale, PointCloud& out) {
  size_t pos = 0;
  long long number = 0;
  while (pos < bytes.size()) {
    size_t end = bytes.find('\n', pos);
    if (end == std::string_view::npos) end = bytes.size();
    std::string_view line = bytes.substr(pos, end - pos);
    pos = end + 1;
    ++number;
    if (const size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    size_t p = 0;
    double v[3];
    std::string_view first = next_token(line, p);
    if (first.empty()) continue;
    bool ok = to_double(first, v[0]);
    for (int k = 1; k < 3 && ok; ++k) ok = to_double(next_token(line, p), v[k]);
    if (!ok) {
      if (out.size() == 0 && number == 1) continue;  // a header line
      return Status::Error("XYZ line " + std::to_string(number) + ": expected three numbers x y z, found '" +
                           std::string(line.substr(0, 60)) + "'");
    }
    out.x.push_back(v[0] * scale);
    out.y.push_back(v[1] * scale);
    out.z.push_back(v[2] * scale);
  }
  return Status::Ok();
}

struct PlyProperty {
  std::string name, type;
  bool list = false;
};
struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<PlyProperty> properties;
};

int type_size(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

// PLY's known types but its floating ones (float, float32, float64, double).
bool is_integer_type(const std::string& t) {
  return type_size(t) != 0 && t.find("float") == std::string::npos && t != "double";
}

double read_binary(const char* p, const std::string& t) {
  auto get = [p](auto v) {
    std::memcpy(&v, p, sizeof v);
    return double(v);
  };
  if (t == "char" || t == "int8") return get(std::int8_t());
  if (t == "uchar" || t == "uint8") return get(std::uint8_t());
  if (t == "short" || t == "int16") return get(std::int16_t());
  if (t == "ushort" || t == "uint16") return get(std::uint16_t());
  if (t == "int" || t == "int32") return get(std::int32_t());
  if (t == "uint" || t == "uint32") return get(std::uint32_t());
  if (t == "float" || t == "float32") return get(float());
  return get(double());
}

Status parse_ply(std::string_view bytes, CloudFormat wanted, double scale, PointCloud& out) {
  size_t pos = 0;
  auto line_at = [&](std::string_view& line) {
    if (pos >= bytes.size()) return false;
    size_t end = bytes.find('\n', pos);
    if (end == std::string_view::npos) end = bytes.size();
    line = bytes.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = end + 1;
    return true;
  };
  std::string_view line;
  if (!line_at(line) || line != "ply") return Status::Error("PLY: the first line must be 'ply'");
  std::string format;
  std::vector<PlyElement> elements;
  bool ended = false;
  while (line_at(line)) {
    std::istringstream f{std::string(line)};
    std::string word;
    f >> word;
    if (word == "format") {
      std::string version;
      f >> format >> version;
      if (format != "ascii" && format != "binary_little_endian")
        return Status::Error("PLY: format '" + format + "' is not supported (ascii or binary_little_endian)");
    } else if (word == "element") {
      PlyElement e;
      if (!(f >> e.name >> e.count) || e.count < 0) return Status::Error("PLY: bad element line '" + std::string(line) + "'");
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) return Status::Error("PLY: property before any element");
      PlyProperty p;
      f >> p.type;
      if (p.type == "list") {
        std::string count_type, item_type;
        if (!(f >> count_type >> item_type >> p.name)) return Status::Error("PLY: bad property line '" + std::string(line) + "'");
        // The count is a number of items: an integer (a float one could be NaN or 1e30).
        if (!is_integer_type(count_type))
          return Status::Error("PLY: list count type '" + count_type + "' of property '" + p.name + "' is not an integer type");
        if (!type_size(item_type))
          return Status::Error("PLY: list item type '" + item_type + "' of property '" + p.name + "' is unknown");
        p.list = true;
        p.type = count_type + " " + item_type;
      } else {
        if (!(f >> p.name)) return Status::Error("PLY: bad property line '" + std::string(line) + "'");
        if (!type_size(p.type)) return Status::Error("PLY: property type '" + p.type + "' is unknown");
      }
      elements.back().properties.push_back(p);
    } else if (word == "end_header") {
      ended = true;
      break;
    } else if (word != "comment" && word != "obj_info" && !word.empty()) {
      return Status::Error("PLY: unknown header line '" + std::string(line) + "'");
    }
  }
  if (!ended) return Status::Error("PLY: no end_header");
  if (format.empty()) return Status::Error("PLY: no format line");
  const bool binary = format == "binary_little_endian";
  if ((wanted == CloudFormat::kPlyAscii && binary) || (wanted == CloudFormat::kPlyBinary && !binary))
    return Status::Error("PLY: format is " + format + ", not the one asked for");
  for (const PlyElement& e : elements) {
    int ix = -1, iy = -1, iz = -1;
    for (size_t k = 0; k < e.properties.size(); ++k) {
      const auto& n = e.properties[k].name;
      if (n == "x") ix = int(k);
      if (n == "y") iy = int(k);
      if (n == "z") iz = int(k);
    }
    const bool vertex = e.name == "vertex";
    if (vertex && (ix < 0 || iy < 0 || iz < 0)) return Status::Error("PLY: the vertex element lacks x, y or z");
    if (vertex && (e.properties[ix].list || e.properties[iy].list || e.properties[iz].list))
      return Status::Error("PLY: vertex x, y, z must not be lists");
    // Records of no properties take no bytes: any count of them is read at once.
    if (e.properties.empty()) continue;
    if (vertex) {
      // The header's count is only a promise: reserve no more than the bytes left could hold
      // (a record takes at least 3 bytes in either format), so that a huge count over a short
      // file ends in the error below, not in an allocation of terabytes.
      const size_t capacity = std::min<size_t>(size_t(e.count), (bytes.size() - std::min(pos, bytes.size())) / 3 + 1);
      out.x.reserve(capacity);
      out.y.reserve(capacity);
      out.z.reserve(capacity);
    }
    for (long long r = 0; r < e.count; ++r) {
      double v[3] = {0, 0, 0};
      if (binary) {
        for (size_t k = 0; k < e.properties.size(); ++k) {
          const PlyProperty& p = e.properties[k];
          if (p.list) {
            const std::string count_type = p.type.substr(0, p.type.find(' '));
            const std::string item_type = p.type.substr(p.type.find(' ') + 1);
            const int cs = type_size(count_type), is = type_size(item_type);
            if (!cs || !is || pos + cs > bytes.size()) return Status::Error("PLY: truncated or bad list in element '" + e.name + "'");
            const double n = read_binary(bytes.data() + pos, count_type);
            pos += cs;
            if (n < 0 || pos + size_t(n) * is > bytes.size()) return Status::Error("PLY: truncated list in element '" + e.name + "'");
            pos += size_t(n) * is;
            continue;
          }
          const int size = type_size(p.type);
          if (pos + size > bytes.size())
            return Status::Error("PLY: file ends in " + e.name + " " + std::to_string(r) + " of " + std::to_string(e.count));
          const double value = read_binary(bytes.data() + pos, p.type);
          pos += size;
          if (vertex && int(k) == ix) v[0] = value;
          if (vertex && int(k) == iy) v[1] = value;
          if (vertex && int(k) == iz) v[2] = value;
        }
      } else {
        if (!line_at(line))
          return Status::Error("PLY: file ends in " + e.name + " " + std::to_string(r) + " of " + std::to_string(e.count));
        size_t p = 0;
        for (size_t k = 0; k < e.properties.size(); ++k) {
          if (e.properties[k].list) break;  // lists end the line for our purpose (faces)
          double value;
          if (!to_double(next_token(line, p), value))
            return Status::Error("PLY: " + e.name + " " + std::to_string(r) + ": property '" + e.properties[k].name + "' is not a number");
          if (vertex && int(k) == ix) v[0] = value;
          if (vertex && int(k) == iy) v[1] = value;
          if (vertex && int(k) == iz) v[2] = value;
        }
      }
      if (vertex) {
        if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
          return Status::Error("PLY: vertex " + std::to_string(r) + " is not finite");
        out.x.push_back(v[0] * scale);
        out.y.push_back(v[1] * scale);
        out.z.push_back(v[2] * scale);
      }
    }
    if (vertex) break;  // elements after the vertices are not needed
  }
  return Status::Ok();
}

}  // namespace

Status parse_point_cloud(std::string_view bytes, CloudFormat format, double scale, PointCloud& out) {
  out = PointCloud();
  if (!(scale > 0) || !std::isfinite(scale)) return Status::Error("scale = " + fmt_num(scale) + " must be > 0");
  const bool ply = bytes.substr(0, 3) == "ply" && (bytes.size() == 3 || bytes[3] == '\n' || bytes[3] == '\r');
  Status s = Status::Ok();
  if (format == CloudFormat::kXyz || (format == CloudFormat::kAuto && !ply)) {
    if (ply) return Status::Error("the file is PLY, not XYZ");
    // Binary data read as text: refuse early with a clear message.
    for (size_t i = 0; i < std::min<size_t>(bytes.size(), 4096); ++i) {
      const unsigned char c = static_cast<unsigned char>(bytes[i]);
      if (c == 0 || (c < 32 && c != '\n' && c != '\r' && c != '\t'))
        return Status::Error("not a point cloud: byte " + std::to_string(i) + " is binary; expected ASCII XYZ or PLY");
    }
    s = parse_xyz(bytes, scale, out);
  } else {
    if (!ply) return Status::Error("not a PLY file: the first line must be 'ply'");
    s = parse_ply(bytes, format, scale, out);
  }
  if (!s.ok()) {
    out = PointCloud();
    return s;
  }
  if (out.size() == 0) return Status::Error("the point cloud has no points");
  return Status::Ok();
}

Status read_point_cloud(const std::string& path, CloudFormat format, double scale, PointCloud& out) {
  std::string bytes;
  RAILCM_RETURN_IF_ERROR(read_bounded_file(path, kMaxScanFileBytes, bytes));
  const Status s = parse_point_cloud(bytes, format, scale, out);
  if (!s.ok()) return Status::Error("'" + path + "': " + s.message());
  return Status::Ok();
}

std::string write_xyz(const PointCloud& c) {
  std::string s;
  s.reserve(c.size() * 40);
  char buf[96];
  for (size_t i = 0; i < c.size(); ++i) {
    const int n = std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g\n", c.x[i], c.y[i], c.z[i]);
    s.append(buf, size_t(n));
  }
  return s;
}

std::string write_ply(const PointCloud& c, bool binary) {
  std::string s = "ply\nformat " + std::string(binary ? "binary_little_endian" : "ascii") +
                  " 1.0\ncomment railcm fixture scan\nelement vertex " + std::to_string(c.size()) +
                  "\nproperty double x\nproperty double y\nproperty double z\nend_header\n";
  if (!binary) return s + write_xyz(c);
  const size_t head = s.size();
  s.resize(head + c.size() * 24);
  for (size_t i = 0; i < c.size(); ++i) {
    const double v[3] = {c.x[i], c.y[i], c.z[i]};
    std::memcpy(&s[head + i * 24], v, 24);
  }
  return s;
}

}  // namespace railcm::geo
