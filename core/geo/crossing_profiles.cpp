#include "core/geo/crossing_profiles.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/format.hpp"

namespace railcm::geo {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

Status CrossingProfiles::validate() const {
  if (x.size() < 2) return Status::Error("crossing profiles: " + std::to_string(x.size()) + " stations, need at least 2");
  if (ny < 2 || !(dy > 0.0) || !std::isfinite(y0))
    return Status::Error("crossing profiles: lateral grid y0 = " + fmt_num(y0) + " m, dy = " + fmt_num(dy) + " m, ny = " +
                         std::to_string(ny) + " is not a grid");
  if (z.size() != x.size() * size_t(ny))
    return Status::Error("crossing profiles: " + std::to_string(z.size()) + " heights for " + std::to_string(x.size()) +
                         " stations of " + std::to_string(ny) + " samples");
  if (split_y.size() != x.size())
    return Status::Error("crossing profiles: " + std::to_string(split_y.size()) + " nose/wing splits for " +
                         std::to_string(x.size()) + " stations");
  const double spacing = x[1] - x[0];
  for (size_t s = 1; s < x.size(); ++s) {
    const double d = x[s] - x[s - 1];
    if (!(d > 0.0) || std::abs(d - spacing) > 1e-6 * std::max(1.0, std::abs(spacing)) + 1e-9)
      return Status::Error("crossing profiles: stations must be equally spaced and increasing; x[" + std::to_string(s) +
                           "] = " + fmt_num(x[s]) + " m follows " + fmt_num(x[s - 1]) + " m");
  }
  for (float v : z)
    if (std::isinf(v)) return Status::Error("crossing profiles: an infinite height");
  return Status::Ok();
}

double CrossingProfiles::z_at(int s, double position) const {
  const double u = (position - y0) / dy;
  if (!(u >= 0.0) || u > double(ny - 1) || s < 0 || s >= stations()) return kNaN;
  const int j = std::min(int(u), ny - 2);
  const double t = u - j;
  const size_t k = size_t(s) * size_t(ny) + size_t(j);
  return (1.0 - t) * z[k] + t * z[k + 1];
}

RailPart CrossingProfiles::part(int s, int j) const {
  const float v = z[size_t(s) * size_t(ny) + size_t(j)];
  if (std::isnan(v)) return RailPart::kNone;
  const double split = split_y[size_t(s)];
  return std::isfinite(split) && y(j) < split ? RailPart::kNose : RailPart::kWing;
}

Status sample_crossing_profiles(const CrossingGeometry& g, double x_begin, double x_end, double station, double y_begin,
                                double y_end, double dy, CrossingProfiles& out) {
  RAILCM_RETURN_IF_ERROR(g.validate());
  if (!(station > 0.0) || !(dy > 0.0))
    return Status::Error("station = " + fmt_num(station) + " m and dy = " + fmt_num(dy) + " m must be > 0");
  if (!(x_end > x_begin) || !(y_end > y_begin))
    return Status::Error("profile range x = [" + fmt_num(x_begin) + ", " + fmt_num(x_end) + "] m, y = [" +
                         fmt_num(y_begin) + ", " + fmt_num(y_end) + "] m is empty");
  const long long first = std::llround(std::ceil(x_begin / station - 1e-9));
  const long long last = std::llround(std::floor(x_end / station + 1e-9));
  const double cells = double(last - first + 1) * ((y_end - y_begin) / dy);
  if (last <= first || cells > 2e7) return Status::Error("profile grid of " + fmt_num(cells) + " samples is empty or too large");
  out = CrossingProfiles();
  out.y0 = y_begin;
  out.dy = dy;
  out.ny = int(std::floor((y_end - y_begin) / dy + 1e-9)) + 1;
  for (long long k = first; k <= last; ++k) out.x.push_back(double(k) * station);
  out.z.resize(out.x.size() * size_t(out.ny));
  out.split_y.resize(out.x.size());
  for (size_t s = 0; s < out.x.size(); ++s) {
    const double x = out.x[s];
    out.split_y[s] = x >= 0.0 ? g.gauge_line_y + nose_width(g, x) + 0.5 * g.flangeway : kNaN;
    for (int j = 0; j < out.ny; ++j) {
      RailPart part;
      out.z[s * size_t(out.ny) + size_t(j)] = float(crossing_height(g, x, out.y(j), part));
    }
  }
  return Status::Ok();
}

Status profiles_to_surface(const CrossingProfiles& p, double dx, int lateral_stride, RunningSurface& out,
                           double fill_length) {
  RAILCM_RETURN_IF_ERROR(p.validate());
  if (!(dx > 0.0)) return Status::Error("dx = " + fmt_num(dx) + " m must be > 0");
  if (lateral_stride < 1) return Status::Error("lateral_stride = " + std::to_string(lateral_stride) + " must be >= 1");
  if (!(fill_length >= 0.0)) return Status::Error("fill_length = " + fmt_num(fill_length) + " m must be >= 0");
  const double spacing = p.x[1] - p.x[0];
  out.x0 = p.x.front();
  out.dx = dx;
  out.nx = int(std::floor((p.x.back() - p.x.front()) / dx + 1e-9)) + 1;
  out.y0 = p.y0;
  out.dy = p.dy * lateral_stride;
  out.ny = (p.ny - 1) / lateral_stride + 1;
  if (double(out.nx) * out.ny > 5e7) return Status::Error("running surface of " + fmt_num(double(out.nx) * out.ny) + " cells is too large");
  out.z.assign(size_t(out.nx) * size_t(out.ny), kNaN);
  out.part.assign(out.z.size(), RailPart::kNone);
  for (int i = 0; i < out.nx; ++i) {
    const double u = (out.x(i) - p.x.front()) / spacing;
    const int s = std::clamp(int(std::floor(u)), 0, p.stations() - 2);
    const double t = std::clamp(u - s, 0.0, 1.0);
    const int nearest = t < 0.5 ? s : s + 1;
    const double sa = p.split_y[size_t(s)], sb = p.split_y[size_t(s) + 1];
    const double split = std::isfinite(sa) && std::isfinite(sb) ? (1.0 - t) * sa + t * sb : p.split_y[size_t(nearest)];
    for (int jo = 0; jo < out.ny; ++jo) {
      const int j = jo * lateral_stride;
      const double a = p.z[size_t(s) * size_t(p.ny) + size_t(j)];
      const double b = p.z[(size_t(s) + 1) * size_t(p.ny) + size_t(j)];
      // Exactly on a station, the other one is not needed.
      double v = kNaN;
      if (t == 0.0) v = a;
      else if (t == 1.0) v = b;
      else if (!std::isnan(a) && !std::isnan(b)) v = (1.0 - t) * a + t * b;
      if (std::isnan(v)) continue;
      const size_t k = size_t(i) * size_t(out.ny) + size_t(jo);
      out.z[k] = v;
      out.part[k] = std::isfinite(split) && p.y(j) < split ? RailPart::kNose : RailPart::kWing;
    }
  }
  if (fill_length > 0.0) {
    const int longest = int(std::floor(fill_length / dx + 1e-9));
    for (int j = 0; j < out.ny; ++j) {
      int last = -1;  // last row with data in this column
      for (int i = 0; i < out.nx; ++i) {
        const size_t k = size_t(i) * size_t(out.ny) + size_t(j);
        if (std::isnan(out.z[k])) continue;
        if (last >= 0 && i - last > 1 && i - last - 1 <= longest) {
          const size_t a = size_t(last) * size_t(out.ny) + size_t(j);
          if (out.part[a] == out.part[k]) {
            for (int m = last + 1; m < i; ++m) {
              const double t = double(m - last) / double(i - last);
              const size_t q = size_t(m) * size_t(out.ny) + size_t(j);
              out.z[q] = (1.0 - t) * out.z[a] + t * out.z[k];
              out.part[q] = out.part[k];
            }
          }
        }
        last = i;
      }
    }
  }
  return Status::Ok();
}

Status nose_wing_height_difference(const CrossingProfiles& p, double x, double y_nose, double y_wing,
                                   double& difference) {
  RAILCM_RETURN_IF_ERROR(p.validate());
  const double spacing = p.x[1] - p.x[0];
  const long long s = std::llround((x - p.x.front()) / spacing);
  if (s < 0 || s >= p.stations())
    return Status::Error("x = " + fmt_num(x) + " m is outside the profiles (" + fmt_num(p.x.front()) + " to " +
                         fmt_num(p.x.back()) + " m)");
  const double split = p.split_y[size_t(s)];
  if (!std::isfinite(split)) return Status::Error("x = " + fmt_num(x) + " m is before the nose tip: no nose there");
  if (!(y_nose < split)) return Status::Error("y_nose = " + fmt_num(y_nose) + " m is not on the nose (nose ends at " + fmt_num(split) + " m)");
  if (!(y_wing >= split)) return Status::Error("y_wing = " + fmt_num(y_wing) + " m is not on the wing rail (it begins at " + fmt_num(split) + " m)");
  const double zn = p.z_at(int(s), y_nose), zw = p.z_at(int(s), y_wing);
  if (std::isnan(zn)) return Status::Error("no nose surface at x = " + fmt_num(p.x[size_t(s)]) + " m, y = " + fmt_num(y_nose) + " m");
  if (std::isnan(zw)) return Status::Error("no wing rail surface at x = " + fmt_num(p.x[size_t(s)]) + " m, y = " + fmt_num(y_wing) + " m");
  difference = zw - zn;
  return Status::Ok();
}

}  // namespace railcm::geo
