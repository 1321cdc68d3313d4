#include "core/sim/track_frf.hpp"

#include <Eigen/SparseLU>
#include <chrono>
#include <cmath>
#include <complex>
#include <numbers>

#include "core/format.hpp"

namespace railcm::sim {
namespace {

using cd = std::complex<double>;
using SparseC = Eigen::SparseMatrix<cd>;

// Loads as a real vector on the track DOFs (downwards force -> negative generalized force).
Vec load_vector(const TrackModel& m, const std::vector<PointLoad>& loads) {
  Vec f = Vec::Zero(m.n_dofs);
  for (const PointLoad& load : loads) {
    const RailPoint rp = m.rail_point(load.rail, load.x);
    for (int i = 0; i < 4; ++i) f[rp.dofs[i]] -= load.force * rp.weights[i];
  }
  return f;
}

// Solves the dynamic-stiffness system per frequency; returns x's projection on `pick`.
Status sweep(const SimParams& p, const TrackModel& m, const Vec& f, const Vec& pick, ConstVecRef freqs,
             Eigen::VectorXcd& out, const StopToken* stop) {
  const auto start = std::chrono::steady_clock::now();
  for (Eigen::Index i = 0; i < freqs.size(); ++i) {
    if (!(freqs[i] > 0) || !std::isfinite(freqs[i])) {
      return Status::Error("frequency " + fmt_num(freqs[i]) + " Hz must be finite and > 0");
    }
  }
  // One complex pattern: K + C + M share it.
  SparseC kc = m.K.cast<cd>(), cc = m.C.cast<cd>(), mc = m.M.cast<cd>();
  const SparseC pattern = kc + cc + mc;
  Eigen::SparseLU<SparseC, Eigen::COLAMDOrdering<int>> lu;
  lu.analyzePattern(pattern);
  const Eigen::VectorXcd fc = f.cast<cd>();
  out.resize(freqs.size());
  for (Eigen::Index i = 0; i < freqs.size(); ++i) {
    const double w = 2 * std::numbers::pi * freqs[i];
    const SparseC a = kc + cd(0, w) * cc - cd(w * w, 0) * mc;
    RAILCM_RETURN_IF_ERROR(check_stop(stop));
    lu.factorize(a);
    if (lu.info() != Eigen::Success) {
      return Status::Error("the dynamic stiffness is singular at " + fmt_num(freqs[i]) + " Hz");
    }
    const Eigen::VectorXcd x = lu.solve(fc);
    out[i] = pick.cast<cd>().dot(x);  // pick is real: dot() conjugates the first argument only
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (s > p.limits.max_seconds) {
      return Status::Error("the FRF sweep exceeded max_seconds = " + fmt_num(p.limits.max_seconds) + " s");
    }
  }
  return Status::Ok();
}

}  // namespace

Status rail_receptance(const SimParams& params, const std::vector<PointLoad>& loads, int rail, double x,
                       ConstVecRef freqs, Eigen::VectorXcd& frf, const StopToken* stop) {
  RAILCM_RETURN_IF_ERROR(params.validate());
  TrackModel m;
  RAILCM_RETURN_IF_ERROR(build_track_model(params, m));
  for (const PointLoad& load : loads) {
    if (load.x < m.rail_start() || load.x > m.rail_end()) {
      return Status::Error("load at x = " + fmt_num(load.x) + " m is off the modelled rails");
    }
  }
  if (x < m.rail_start() || x > m.rail_end()) return Status::Error("x = " + fmt_num(x) + " m is off the modelled rails");
  const Vec f = load_vector(m, loads);
  Vec pick = Vec::Zero(m.n_dofs);
  const RailPoint rp = m.rail_point(rail, x);
  for (int i = 0; i < 4; ++i) pick[rp.dofs[i]] += rp.weights[i];
  return sweep(params, m, f, pick, freqs, frf, stop);
}

Status track_frf(const SimParams& params, FrfResponse response, ConstVecRef freqs, Eigen::VectorXcd& frf,
                 const StopToken* stop) {
  RAILCM_RETURN_IF_ERROR(params.validate());
  TrackModel m;
  RAILCM_RETURN_IF_ERROR(build_track_model(params, m));
  const double xs = m.sleeper_x[m.sensor_sleeper];
  if (response == FrfResponse::kRailReceptance) {
    const double xm = xs + 0.5 * params.sleeper_spacing;
    Eigen::VectorXcd h;
    RAILCM_RETURN_IF_ERROR(rail_receptance(params, {{0, xm, -1.0}}, 0, xm, freqs, h, stop));
    frf = h;  // a unit upward load gives the receptance with z up
    return Status::Ok();
  }
  const Vec f = load_vector(m, {{0, xs, -1.0}});
  Vec pick = Vec::Zero(m.n_dofs);
  pick[m.sensor_dof()] = 1;
  Eigen::VectorXcd h;
  RAILCM_RETURN_IF_ERROR(sweep(params, m, f, pick, freqs, h, stop));
  frf.resize(h.size());
  for (Eigen::Index i = 0; i < h.size(); ++i) {
    const double w = 2 * std::numbers::pi * freqs[i];
    frf[i] = -w * w * h[i];  // accelerance
  }
  return Status::Ok();
}

}  // namespace railcm::sim
