// Parametric crossing running surface (nose and wing rail) as a height field z(x, y) in the
// track frame: x = 0 at the actual nose tip, +x towards the heel; y from the taping line of the
// centred wheel, positive towards its field side; z from the top of the wing rail, positive up.
// The nominal numbers and their reasoning: fixtures/geometry/nominal_crossing.md.
#pragma once

#include <cstdint>
#include <vector>

#include "core/status.hpp"

namespace railcm::geo {

enum class RailPart : std::uint8_t { kNone = 0, kWing = 1, kNose = 2 };

// A regular grid: x_i = x0 + i*dx (i < nx), y_j = y0 + j*dy (j < ny); z and part row-major by x
// (index i*ny + j). z is NaN where there is no running surface (flangeway, beyond the rails).
struct RunningSurface {
  double x0 = 0.0, dx = 0.0, y0 = 0.0, dy = 0.0;
  int nx = 0, ny = 0;
  std::vector<double> z;
  std::vector<RailPart> part;

  double x(int i) const { return x0 + dx * i; }
  double y(int j) const { return y0 + dy * j; }
  Status validate() const;
};

struct CrossingGeometry {
  double angle_ratio = 18.5;         // crossing angle 1:N (tan)
  double gauge_line_y = -0.0325;     // m, straight running edge of the nose
  double nose_tip_width = 0.012;     // m, between running edges at the actual tip
  double nose_tip_drop = 0.006;      // m, nose top below the top of rail at the tip
  double nose_full_width = 0.0747;   // m, nose width where its top reaches the top of rail (from the paper's 3.5 mm at 500 mm on HO 22A)
  double flangeway = 0.041;          // m, nose diagonal edge to wing rail gauge edge
  double head_width = 0.072;         // m, wing rail head
  double corner_radius = 0.013;      // m, edge rounding of nose and wing rail

  // Degradation (zero for the nominal crossing). Raised-cosine shapes: full value at the centre,
  // zero at centre +- half_length.
  double nose_wear_depth = 0.0;       // m, lowering of the nose top (wear, plastic deformation)
  double nose_wear_centre = 0.15;     // m
  double nose_wear_half_length = 0.35;
  double nose_batter_depth = 0.0;     // m, local lowering of the nose top where wheels land (batter)
  double nose_batter_centre = 0.265;  // m
  double nose_batter_half_length = 0.135;
  double wing_wear_depth = 0.0;       // m, lowering of the wing rail top
  double wing_wear_centre = 0.0;
  double wing_wear_half_length = 0.4;
  double wing_batter_depth = 0.0;     // m, local lowering of the wing rail top where wheels run off it
  double wing_batter_centre = 0.6;    // m
  double wing_batter_half_length = 0.2;
  double dip_depth = 0.0;             // m, settlement of both rails
  double dip_centre = 0.2;
  double dip_half_length = 1.0;
  double waviness_amplitude = 0.0;    // m, sinusoid on both rails
  double waviness_wavelength = 0.08;  // m
  double waviness_start = -0.3;       // m, faded in and out over one wavelength
  double waviness_end = 0.8;

  Status validate() const;
  // Derived: x where the nose top reaches the top of rail, and the wing rail's knuckle.
  double nose_full_height_x() const { return (nose_full_width - nose_tip_width) * angle_ratio; }
  double knuckle_x() const { return -(nose_tip_width + flangeway) * angle_ratio; }
};

// Nose width (m) between its running edges at x (m); <= 0 before the nose tip region.
double nose_width(const CrossingGeometry& g, double x);

// Height (m) of the surface at (x, y) and which rail carries it; NaN and kNone where there is
// no surface. Where nose and wing rail overlap laterally (never for valid geometry) the higher wins.
double crossing_height(const CrossingGeometry& g, double x, double y, RailPart& part);

// Samples the surface on a grid over [x_begin, x_end] x [y_begin, y_end].
Status make_running_surface(const CrossingGeometry& g, double x_begin, double x_end, double dx, double y_begin,
                            double y_end, double dy, RunningSurface& out);

}  // namespace railcm::geo
