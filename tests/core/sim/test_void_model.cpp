// The bilinear void model (paper section 3.1): a voided bearer's ballast carries no force until
// the bearer has moved down by the void depth. Checked against an independent static solve: an
// active-set loop that refactorises the full stiffness (Eigen's own LDLT) on every change.
#include <gtest/gtest.h>

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>

#include "core/sim/simulator.hpp"
#include "core/sim/track_model.hpp"

namespace railcm::sim {
namespace {

// Static track displacements under wheel loads with the voided bearers' bilinear springs.
Vec reference_static(const TrackModel& m, const std::vector<std::pair<RailPoint, double>>& loads, double depth,
                     int& closed_count) {
  Vec f = Vec::Zero(m.n_dofs);
  for (const auto& [rp, force] : loads)
    for (int i = 0; i < 4; ++i) f[rp.dofs[i]] -= force * rp.weights[i];
  std::vector<char> closed(m.void_dofs.size(), 0);
  Vec u;
  for (int pass = 0; pass < 100; ++pass) {
    SparseMat k = m.K;
    Vec rhs = f;
    for (size_t j = 0; j < closed.size(); ++j) {
      if (!closed[j]) continue;
      k.coeffRef(m.void_dofs[j], m.void_dofs[j]) += m.void_k[j];  // force -k (w + d)
      rhs[m.void_dofs[j]] -= m.void_k[j] * depth;
    }
    Eigen::SimplicialLDLT<SparseMat> ldlt(k);
    u = ldlt.solve(rhs);
    std::vector<char> next(closed.size());
    for (size_t j = 0; j < closed.size(); ++j) next[j] = u[m.void_dofs[j]] < -depth;
    if (next == closed) break;
    closed = next;
  }
  closed_count = static_cast<int>(std::count(closed.begin(), closed.end(), 1));
  return u;
}

TEST(VoidModel, StaticStartMatchesAnIndependentActiveSetSolve) {
  SimParams p;
  p.voided_sleepers = 3;
  p.void_depth = 0.2e-3;
  p.dip_angle = 0;
  p.distance = 8;
  // Put the voids under the leading wheelset's start position.
  p.void_center = p.sensor_position - p.distance / 2 + p.vehicle.axle_spacing / 2;
  p.limits.max_steps = kMaxStepsCeiling;  // the most allowed (the run needs far fewer)
  SimResult r;
  p.speed = 40;
  ASSERT_TRUE(simulate(p, r).ok());
  TrackModel m;
  ASSERT_TRUE(build_track_model(p, m));
  std::vector<std::pair<RailPoint, double>> loads;
  for (int wheel = 0; wheel < 4; ++wheel) {
    const double x = r.x_lead[0] - (wheel / 2) * p.vehicle.axle_spacing;
    loads.emplace_back(m.rail_point(wheel % 2, x), r.static_wheel_load[wheel]);
  }
  int closed = 0;
  const Vec u = reference_static(m, loads, p.void_depth, closed);
  double max_diff = 0, max_disp = 0;
  for (size_t j = 0; j < m.sleeper_x.size(); ++j) {
    const double ref = u[m.sleeper_dof[j][m.seat_node[j][0]]];
    max_diff = std::max(max_diff, std::abs(r.sleeper_displacement(0, j) - ref));
    max_disp = std::max(max_disp, std::abs(ref));
  }
  std::printf("[voids] static start over 3 voided bearers (0.2 mm): %d of %zu void springs closed; largest bearer "
              "displacement %.4f mm, largest difference to the reference %.2e mm\n", closed, m.void_dofs.size(),
              max_disp * 1e3, max_diff * 1e3);
  EXPECT_GT(closed, 0);
  EXPECT_LT(closed, static_cast<int>(m.void_dofs.size()));  // the set is really bilinear here
  EXPECT_LT(max_diff, 1e-4 * max_disp);
}

TEST(VoidModel, QuasiStaticPassageOverVoidsFollowsTheNonlinearStaticSolution) {
  SimParams p;
  p.voided_sleepers = 4;
  p.void_depth = 1.0e-3;
  p.dip_angle = 0;
  p.speed = 5;
  p.time_step = 2.5e-4;
  p.output_rate = 1000;
  p.element_length = 0.3;
  SimResult r;
  const Status s = simulate(p, r);
  ASSERT_TRUE(s.ok()) << s.message();
  TrackModel m;
  ASSERT_TRUE(build_track_model(p, m));
  const int sensor = m.sensor_sleeper;
  double peak_ref = 0, peak_sim = 0, max_err = 0;
  int steps_checked = 0;
  for (Eigen::Index k = 0; k < r.t.size(); k += 100) {
    std::vector<std::pair<RailPoint, double>> loads;
    for (int wheel = 0; wheel < 4; ++wheel) {
      const double x = r.x_lead[k] - (wheel / 2) * p.vehicle.axle_spacing;
      loads.emplace_back(m.rail_point(wheel % 2, x), r.static_wheel_load[wheel]);
    }
    int closed = 0;
    const Vec u = reference_static(m, loads, p.void_depth, closed);
    const double ref = u[m.sleeper_dof[sensor][m.seat_node[sensor][0]]];
    const double sim = r.sleeper_displacement(k, sensor);
    peak_ref = std::min(peak_ref, ref);
    peak_sim = std::min(peak_sim, sim);
    max_err = std::max(max_err, std::abs(sim - ref));
    ++steps_checked;
  }
  std::printf("[voids] 5 m/s over 4 voided bearers (1 mm): instrumented bearer peak %.4f mm (static nonlinear "
              "%.4f mm); largest difference %.2f%% of the peak over %d instants\n", peak_sim * 1e3, peak_ref * 1e3,
              100 * max_err / std::abs(peak_ref), steps_checked);
  EXPECT_LT(peak_ref, -p.void_depth);  // the void closes under the bogie
  EXPECT_LT(max_err / std::abs(peak_ref), 0.05);
  EXPECT_EQ(r.unconverged_steps, 0);
}

}  // namespace
}  // namespace railcm::sim
