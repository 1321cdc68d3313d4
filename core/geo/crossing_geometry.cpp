#include "core/geo/crossing_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "core/format.hpp"

namespace railcm::geo {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double raised_cosine(double x, double centre, double half_length) {
  const double u = (x - centre) / half_length;
  if (!(std::abs(u) < 1.0)) return 0.0;
  return 0.5 * (1.0 + std::cos(std::numbers::pi * u));
}

// Height below the flat top at lateral distance u (>= 0) from a rounded edge.
double corner_drop(double u, double r) {
  if (u >= r) return 0.0;
  const double v = r - u;
  return r - std::sqrt(r * r - v * v);
}

double waviness(const CrossingGeometry& g, double x) {
  if (g.waviness_amplitude == 0.0 || x <= g.waviness_start || x >= g.waviness_end) return 0.0;
  const double lambda = g.waviness_wavelength;
  double fade = 1.0;
  const double from_start = x - g.waviness_start, to_end = g.waviness_end - x;
  if (from_start < lambda) fade *= 0.5 * (1.0 - std::cos(std::numbers::pi * from_start / lambda));
  if (to_end < lambda) fade *= 0.5 * (1.0 - std::cos(std::numbers::pi * to_end / lambda));
  return g.waviness_amplitude * fade * std::sin(2.0 * std::numbers::pi * from_start / lambda);
}

Status positive(const char* name, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) return Status::Error(std::string(name) + " = " + fmt_num(v) + " must be > 0");
  return Status::Ok();
}
Status non_negative(const char* name, double v) {
  if (!(v >= 0.0) || !std::isfinite(v)) return Status::Error(std::string(name) + " = " + fmt_num(v) + " must be >= 0");
  return Status::Ok();
}

}  // namespace

Status RunningSurface::validate() const {
  if (nx < 2 || ny < 1) return Status::Error("running surface grid is " + std::to_string(nx) + " x " + std::to_string(ny) + ", needs nx >= 2 and ny >= 1");
  if (!(dx > 0.0) || !(dy > 0.0)) return Status::Error("running surface spacing dx = " + fmt_num(dx) + " m, dy = " + fmt_num(dy) + " m must be > 0");
  const size_t n = size_t(nx) * size_t(ny);
  if (z.size() != n || part.size() != n)
    return Status::Error("running surface has " + std::to_string(z.size()) + " heights and " + std::to_string(part.size()) +
                         " labels for a " + std::to_string(nx) + " x " + std::to_string(ny) + " grid");
  return Status::Ok();
}

Status CrossingGeometry::validate() const {
  RAILCM_RETURN_IF_ERROR(positive("angle_ratio", angle_ratio));
  RAILCM_RETURN_IF_ERROR(positive("nose_tip_width", nose_tip_width));
  RAILCM_RETURN_IF_ERROR(non_negative("nose_tip_drop", nose_tip_drop));
  RAILCM_RETURN_IF_ERROR(positive("flangeway", flangeway));
  RAILCM_RETURN_IF_ERROR(positive("head_width", head_width));
  RAILCM_RETURN_IF_ERROR(positive("corner_radius", corner_radius));
  RAILCM_RETURN_IF_ERROR(positive("nose_wear_half_length", nose_wear_half_length));
  RAILCM_RETURN_IF_ERROR(positive("nose_batter_half_length", nose_batter_half_length));
  RAILCM_RETURN_IF_ERROR(positive("wing_wear_half_length", wing_wear_half_length));
  RAILCM_RETURN_IF_ERROR(positive("wing_batter_half_length", wing_batter_half_length));
  RAILCM_RETURN_IF_ERROR(positive("dip_half_length", dip_half_length));
  RAILCM_RETURN_IF_ERROR(positive("waviness_wavelength", waviness_wavelength));
  if (!(nose_full_width > nose_tip_width))
    return Status::Error("nose_full_width = " + fmt_num(nose_full_width) + " m must exceed nose_tip_width = " +
                         fmt_num(nose_tip_width) + " m");
  if (!std::isfinite(gauge_line_y) || !std::isfinite(nose_wear_depth) ||
      !std::isfinite(nose_batter_depth) || !std::isfinite(nose_batter_centre) || !std::isfinite(wing_wear_depth) ||
      !std::isfinite(wing_batter_depth) || !std::isfinite(wing_batter_centre) ||
      !std::isfinite(dip_depth) || !std::isfinite(waviness_amplitude) || !std::isfinite(nose_wear_centre) ||
      !std::isfinite(wing_wear_centre) || !std::isfinite(dip_centre) || !std::isfinite(waviness_start) ||
      !std::isfinite(waviness_end))
    return Status::Error("crossing geometry has a non-finite parameter");
  return Status::Ok();
}

double nose_width(const CrossingGeometry& g, double x) { return g.nose_tip_width + x / g.angle_ratio; }

double crossing_height(const CrossingGeometry& g, double x, double y, RailPart& part) {
  part = RailPart::kNone;
  double best = kNaN;
  const double common = -g.dip_depth * raised_cosine(x, g.dip_centre, g.dip_half_length) + waviness(g, x);
  // Nose: from x = 0 (the actual tip, cut square), between the gauge line and its diagonal edge.
  if (x >= 0.0) {
    const double b = nose_width(g, x);
    const double u = std::min(y - g.gauge_line_y, g.gauge_line_y + b - y);
    if (u >= 0.0) {
      const double ramp = std::max(0.0, 1.0 - x / g.nose_full_height_x());
      const double top = -g.nose_tip_drop * ramp - g.nose_wear_depth * raised_cosine(x, g.nose_wear_centre, g.nose_wear_half_length) -
                         g.nose_batter_depth * raised_cosine(x, g.nose_batter_centre, g.nose_batter_half_length);
      best = top - corner_drop(u, g.corner_radius) + common;
      part = RailPart::kNose;
    }
  }
  // Wing rail: gauge edge on the gauge line ahead of the knuckle, then parallel to the nose's
  // diagonal edge at the flangeway distance.
  const double edge = x <= g.knuckle_x() ? g.gauge_line_y : g.gauge_line_y + nose_width(g, x) + g.flangeway;
  const double u = y - edge;
  if (u >= 0.0 && u <= g.head_width) {
    const double top = -g.wing_wear_depth * raised_cosine(x, g.wing_wear_centre, g.wing_wear_half_length) -
                       g.wing_batter_depth * raised_cosine(x, g.wing_batter_centre, g.wing_batter_half_length);
    const double h = top - corner_drop(u, g.corner_radius) + common;
    if (!(h <= best)) {
      best = h;
      part = RailPart::kWing;
    }
  }
  return best;
}

Status make_running_surface(const CrossingGeometry& g, double x_begin, double x_end, double dx, double y_begin,
                            double y_end, double dy, RunningSurface& out) {
  RAILCM_RETURN_IF_ERROR(g.validate());
  RAILCM_RETURN_IF_ERROR(positive("dx", dx));
  RAILCM_RETURN_IF_ERROR(positive("dy", dy));
  if (!(x_end > x_begin)) return Status::Error("x_end = " + fmt_num(x_end) + " m must exceed x_begin = " + fmt_num(x_begin) + " m");
  if (!(y_end > y_begin)) return Status::Error("y_end = " + fmt_num(y_end) + " m must exceed y_begin = " + fmt_num(y_begin) + " m");
  const double cells = (x_end - x_begin) / dx * ((y_end - y_begin) / dy);
  if (cells > 5e7) return Status::Error("grid of " + fmt_num(cells) + " cells is too large (limit 5e7)");
  out.x0 = x_begin;
  out.dx = dx;
  out.y0 = y_begin;
  out.dy = dy;
  out.nx = int(std::floor((x_end - x_begin) / dx + 1e-9)) + 1;
  out.ny = int(std::floor((y_end - y_begin) / dy + 1e-9)) + 1;
  out.z.resize(size_t(out.nx) * size_t(out.ny));
  out.part.resize(out.z.size());
  for (int i = 0; i < out.nx; ++i)
    for (int j = 0; j < out.ny; ++j) {
      const size_t k = size_t(i) * size_t(out.ny) + size_t(j);
      out.z[k] = crossing_height(g, out.x(i), out.y(j), out.part[k]);
    }
  return Status::Ok();
}

}  // namespace railcm::geo
