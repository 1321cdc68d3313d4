#include "core/sim/track_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/format.hpp"

namespace railcm::sim {
namespace {

using Triplets = std::vector<Eigen::Triplet<double>>;

void add_block(Triplets& t, const Mat4& m, const std::array<int, 4>& dofs) {
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) t.emplace_back(dofs[i], dofs[j], m(i, j));
}

void add_spring(Triplets& t, int a, int b, double k) {
  t.emplace_back(a, a, k);
  t.emplace_back(b, b, k);
  t.emplace_back(a, b, -k);
  t.emplace_back(b, a, -k);
}

// Bearer length of a crossing panel: it carries the through track and the diverging track,
// whose centre line is 1.5 m (one rail spacing) from the through one at the nose tip and
// diverges at 1:N; each end overhangs its outer rail by 0.55 m like a plain sleeper. Real
// bearers come in 0.1 m steps.
double bearer_length(double x, double crossing_ratio) {
  const double length = kPlainSleeperLength + 1.5 + x / crossing_ratio;
  const double stepped = std::ceil(length * 10.0 - 1e-9) / 10.0;
  return std::max(kPlainSleeperLength, stepped);
}

}  // namespace

BeamSection rail_60e1_section(bool euler_bernoulli) {
  const double E = 210e9, nu = 0.3, area = 76.70e-4, inertia = 3038e-8, mass = 60.21;
  const double shear_coefficient = 0.4;  // 0.34-0.4 for rail sections
  const double density = mass / area;
  BeamSection s;
  s.EI = E * inertia;
  s.kGA = shear_coefficient * E / (2 * (1 + nu)) * area;
  s.rhoA = mass;
  s.rhoI = density * inertia;
  if (euler_bernoulli) {
    s.kGA = std::numeric_limits<double>::infinity();  // shear parameter 0: Hermite element
    s.rhoI = 0;
  }
  return s;
}

BeamSection sleeper_section(double mass_per_length, bool rigid) {
  const double E = 30e9, nu = 0.2, b = kSleeperWidth, h = kSleeperHeight;
  const double area = b * h, inertia = b * h * h * h / 12;
  BeamSection s;
  s.EI = E * inertia;
  s.kGA = (5.0 / 6.0) * E / (2 * (1 + nu)) * area;
  s.rhoA = mass_per_length;
  s.rhoI = mass_per_length / area * inertia;
  if (rigid) {
    s.EI *= 1e6;
    s.kGA *= 1e6;
  }
  return s;
}

RailPoint TrackModel::rail_point(int rail, double x) const {
  RailPoint p;
  const double h = rail_element_length;
  const int n_el = static_cast<int>(rail_x.size()) - 1;
  int e = static_cast<int>(std::floor((x - rail_x.front()) / h));
  e = std::clamp(e, 0, n_el - 1);
  const double xi = std::clamp((x - rail_x[e]) / h, 0.0, 1.0);
  const BeamSection& s = rail_sections[rail][e];
  p.element = e;
  const int d0 = rail_dof[rail][e], d1 = rail_dof[rail][e + 1];
  p.dofs = {d0, d0 + 1, d1, d1 + 1};
  p.weights = beam_shape(s, h, xi);
  p.local_compliance = clamped_point_compliance(s, h, xi);
  return p;
}

Status build_track_model(const SimParams& p, TrackModel& m) {
  m = TrackModel();
  const int ns = p.n_sleepers;
  const double s = p.sleeper_spacing;
  const bool crossing = p.track == "crossing";

  // Sleepers: the middle one is the instrumented sleeper, at sensor_position.
  m.sensor_sleeper = ns / 2;
  for (int j = 0; j < ns; ++j) {
    const double x = p.sensor_position + (j - m.sensor_sleeper) * s;
    const double length = crossing ? bearer_length(x, p.crossing_ratio) : kPlainSleeperLength;
    m.sleeper_x.push_back(x);
    m.sleeper_length.push_back(length);
    m.sleeper_y0.push_back(kRailY[1] - (kPlainSleeperLength / 2 - 0.75));
  }
  // Voided sleepers: the voided_sleepers consecutive ones whose middle is nearest void_center.
  if (p.voided_sleepers > 0) {
    const int n = p.voided_sleepers;
    int best = 0;
    double best_d = 1e300;
    for (int first = 0; first + n <= ns; ++first) {
      const double mid = 0.5 * (m.sleeper_x[first] + m.sleeper_x[first + n - 1]);
      const double d = std::abs(mid - p.void_center_value());
      if (d < best_d - 1e-12) best_d = d, best = first;
    }
    for (int j = best; j < best + n; ++j) m.voided.push_back(j);
  }

  // Rails: equal elements, an even number per span so that mid-span is a node; half a span of
  // rail beyond the end sleepers.
  m.elements_per_span = 2 * static_cast<int>(std::ceil(s / (2 * p.element_length) - 1e-9));
  m.rail_element_length = s / m.elements_per_span;
  const int n_rail_el = ns * m.elements_per_span;
  const double x0 = m.sleeper_x.front() - s / 2;
  for (int i = 0; i <= n_rail_el; ++i) m.rail_x.push_back(x0 + i * m.rail_element_length);
  for (int j = 0; j < ns; ++j) m.sleeper_rail_node.push_back(m.elements_per_span / 2 + j * m.elements_per_span);

  const BeamSection plain = rail_60e1_section(p.rail_beam == "euler-bernoulli");
  BeamSection zone = plain;  // nose + wing rails: 3x the 60E1 section (Table 4 note)
  zone.EI *= 3 * p.rail_bending_factor;
  zone.kGA *= 3;
  zone.rhoA *= 3;
  zone.rhoI *= 3;
  for (int r = 0; r < 2; ++r) {
    for (int e = 0; e < n_rail_el; ++e) {
      const double mid = 0.5 * (m.rail_x[e] + m.rail_x[e + 1]);
      const bool in_zone = crossing && r == 0 && mid >= p.crossing_start && mid <= p.crossing_end;
      m.rail_sections[r].push_back(in_zone ? zone : plain);
    }
  }

  // DOF numbering, sleeper by sleeper along the track so that the matrix stays banded.
  int dof = 0;
  for (int r = 0; r < 2; ++r) m.rail_dof[r].assign(m.rail_x.size(), -1);
  m.sleeper_dof.resize(ns);
  m.sleeper_node_y.resize(ns);
  m.seat_node.resize(ns);
  m.sensor_node.resize(ns);
  size_t next_rail = 0;
  for (int j = 0; j < ns; ++j) {
    const int last_rail_node = (j == ns - 1) ? static_cast<int>(m.rail_x.size()) - 1
                                             : m.sleeper_rail_node[j] + m.elements_per_span / 2;
    for (; static_cast<int>(next_rail) <= last_rail_node; ++next_rail) {
      for (int r = 0; r < 2; ++r) {
        m.rail_dof[r][next_rail] = dof;
        dof += 2;
      }
    }
    // Bearer nodes: ends, both rail seats and the sensor point, subdivided evenly.
    const double y0 = m.sleeper_y0[j], y1 = y0 + m.sleeper_length[j];
    std::vector<double> fixed = {y0, kRailY[1], kRailY[0], y1};
    if (p.sensor_lateral > y0 && p.sensor_lateral < y1) fixed.push_back(p.sensor_lateral);
    std::sort(fixed.begin(), fixed.end());
    fixed.erase(std::unique(fixed.begin(), fixed.end(), [](double a, double b) { return std::abs(a - b) < 1e-9; }),
                fixed.end());
    std::vector<double>& ys = m.sleeper_node_y[j];
    for (size_t k = 0; k + 1 < fixed.size(); ++k) {
      const int n = std::max(1, static_cast<int>(std::ceil((fixed[k + 1] - fixed[k]) / p.sleeper_element_length - 1e-9)));
      for (int i = 0; i < n; ++i) ys.push_back(fixed[k] + (fixed[k + 1] - fixed[k]) * i / n);
    }
    ys.push_back(fixed.back());
    auto nearest = [&](double y) {
      int best = 0;
      for (size_t k = 0; k < ys.size(); ++k)
        if (std::abs(ys[k] - y) < std::abs(ys[best] - y)) best = static_cast<int>(k);
      return best;
    };
    m.seat_node[j] = {nearest(kRailY[0]), nearest(kRailY[1])};
    m.sensor_node[j] = nearest(p.sensor_lateral);
    for (size_t k = 0; k < ys.size(); ++k) {
      m.sleeper_dof[j].push_back(dof);
      dof += 2;
    }
  }
  m.n_dofs = dof;
  if (m.n_dofs + 7 > p.limits.max_dofs) {
    return Status::Error("the model has " + std::to_string(m.n_dofs + 7) + " DOFs, above max_dofs = " +
                         fmt_num(p.limits.max_dofs) + " (coarsen element_length or raise max_dofs)");
  }

  Triplets tk, tc, tm;
  // Rails.
  for (int r = 0; r < 2; ++r) {
    for (int e = 0; e < n_rail_el; ++e) {
      const int a = m.rail_dof[r][e], b = m.rail_dof[r][e + 1];
      const std::array<int, 4> dofs = {a, a + 1, b, b + 1};
      add_block(tk, beam_stiffness(m.rail_sections[r][e], m.rail_element_length), dofs);
      add_block(tm, beam_mass(m.rail_sections[r][e], m.rail_element_length), dofs);
    }
  }
  // Bearers, pads and ballast.
  const BeamSection sleeper = sleeper_section(p.sleeper_mass, p.sleeper_model == "rigid");
  const double kp = p.pad_stiffness_value(), cp = p.pad_damping_value();
  for (int j = 0; j < ns; ++j) {
    const std::vector<double>& ys = m.sleeper_node_y[j];
    const bool is_voided = std::find(m.voided.begin(), m.voided.end(), j) != m.voided.end();
    for (size_t k = 0; k + 1 < ys.size(); ++k) {
      const int a = m.sleeper_dof[j][k], b = m.sleeper_dof[j][k + 1];
      const double len = ys[k + 1] - ys[k];
      add_block(tk, beam_stiffness(sleeper, len), {a, a + 1, b, b + 1});
      add_block(tm, beam_mass(sleeper, len), {a, a + 1, b, b + 1});
    }
    for (size_t k = 0; k < ys.size(); ++k) {
      const double left = k > 0 ? ys[k] - ys[k - 1] : 0.0;
      const double right = k + 1 < ys.size() ? ys[k + 1] - ys[k] : 0.0;
      const double tributary = 0.5 * (left + right);
      const int d = m.sleeper_dof[j][k];
      if (is_voided) {
        m.void_dofs.push_back(d);
        m.void_k.push_back(p.ballast_stiffness * tributary);
        m.void_c.push_back(p.ballast_damping * tributary);
      } else {
        tk.emplace_back(d, d, p.ballast_stiffness * tributary);
        tc.emplace_back(d, d, p.ballast_damping * tributary);
      }
    }
    for (int r = 0; r < 2; ++r) {
      const int rail = m.rail_dof[r][m.sleeper_rail_node[j]];
      const int seat = m.sleeper_dof[j][m.seat_node[j][r]];
      add_spring(tk, rail, seat, kp);
      add_spring(tc, rail, seat, cp);
    }
  }
  m.K.resize(m.n_dofs, m.n_dofs);
  m.C.resize(m.n_dofs, m.n_dofs);
  m.M.resize(m.n_dofs, m.n_dofs);
  m.K.setFromTriplets(tk.begin(), tk.end());
  m.C.setFromTriplets(tc.begin(), tc.end());
  m.M.setFromTriplets(tm.begin(), tm.end());
  return Status::Ok();
}

}  // namespace railcm::sim
