#include "core/sim/simulator.hpp"

#include <Eigen/CholmodSupport>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/format.hpp"
#include "core/sim/contact_law.hpp"
#include "core/sim/interface_solver.hpp"
#include "core/sim/sensor_model.hpp"
#include "core/sim/track_model.hpp"
#include "core/sim/vehicle_model.hpp"

namespace railcm::sim {
namespace {

using Clock = std::chrono::steady_clock;
using Cholesky = Eigen::CholmodSimplicialLDLT<SparseMat, Eigen::Lower>;

// Memory for the precomputed interface columns (n DOFs x interface DOFs doubles).
constexpr double kMaxInterfaceBytes = 512.0 * 1048576;

// Where a trajectory departs from its constant ends: [first, last] in m.
struct Extent {
  bool active = false;
  double first = 0, last = 0;
};

Extent excitation_extent(const WheelTrajectory& t) {
  Extent e;
  const size_t n = t.x.size();
  if (n < 2) return e;
  size_t i0 = 0;
  while (i0 < n && std::abs(t.z[i0] - t.z[0]) <= 1e-12) ++i0;
  if (i0 == n) return e;
  size_t i1 = n - 1;
  while (i1 > 0 && std::abs(t.z[i1] - t.z[n - 1]) <= 1e-12) --i1;
  e.active = true;
  e.first = t.x[i0 - 1];
  e.last = t.x[std::min(i1 + 1, n - 1)];
  return e;
}

class Run {
 public:
  Run(const SimParams& p, const SimExcitation& e, const StopToken* stop)
      : p_(p), ex_(e), stop_(stop), law_(p.contact == "linear", p.vehicle.wheel_radius, p.static_wheel_load()) {}

  Status execute(SimResult& out);

 private:
  double wheel_x(int wheel, double t) const {
    return x_bogie0_ + dir_ * p_.speed * t + vehicle_.wheelset_offset[wheel / 2];
  }
  double lateral(int wheel) const { return contact_lateral(p_.vehicle, wheel % 2); }
  int wheel_dof(int wheel, bool roll) const {
    return nt_ + (roll ? wheelset_roll(wheel / 2) : wheelset_bounce(wheel / 2));
  }
  Status check_layout(double duration) const;
  void assemble();
  Status factorise(const SparseMat& a, Cholesky& chol, const char* what);
  Status contact_at(int wheel, double t, const std::vector<int>& local_of, double matrix_stiffness,
                    InterfaceContact& c, RailPoint& rp) const;
  Status static_equilibrium(Vec& u0, double q0[4], std::vector<char>& closed0, std::vector<double>& g0,
                            InterfaceResult& init_guess);
  Status check_clock(Clock::time_point start) const;

  const SimParams& p_;
  const SimExcitation& ex_;
  const StopToken* stop_;  // may be null
  ContactLaw law_;
  TrackModel track_;
  VehicleModel vehicle_;
  int nt_ = 0, n_ = 0;
  double dir_ = 1, x_bogie0_ = 0;
  SparseMat K_, C_, M_;
  Vec f_ext_;
  int factorisations_ = 0;
};

// The wall-clock limit and the caller's stop token (polled on its own at every time step too).
Status Run::check_clock(Clock::time_point start) const {
  RAILCM_RETURN_IF_ERROR(check_stop(stop_));
  const double s = std::chrono::duration<double>(Clock::now() - start).count();
  if (s > p_.limits.max_seconds) {
    return Status::Error("the run exceeded max_seconds = " + fmt_num(p_.limits.max_seconds) + " s of wall time");
  }
  return Status::Ok();
}

Status Run::check_layout(double duration) const {
  const char* names[2][2] = {{"leading wheelset, crossing rail", "leading wheelset, other rail"},
                             {"trailing wheelset, crossing rail", "trailing wheelset, other rail"}};
  for (int w = 0; w < 2; ++w) {
    for (int side = 0; side < 2; ++side) {
      RAILCM_RETURN_IF_ERROR(ex_.wheel[w][side].validate(names[w][side]));
    }
  }
  const double margin_rail = 2.0;
  for (int wheel = 0; wheel < 4; ++wheel) {
    const double a = wheel_x(wheel, 0), b = wheel_x(wheel, duration);
    const double lo = std::min(a, b), hi = std::max(a, b);
    if (lo < track_.rail_start() + margin_rail || hi > track_.rail_end() - margin_rail) {
      return Status::Error("distance = " + fmt_num(p_.distance) + " m takes a wheel from x = " + fmt_num(a) +
                           " m to " + fmt_num(b) + " m, closer than " + fmt_num(margin_rail) +
                           " m to the ends of the modelled track [" + fmt_num(track_.rail_start()) + ", " +
                           fmt_num(track_.rail_end()) + "] m (reduce distance or add sleepers)");
    }
    const Extent e = excitation_extent(ex_.wheel[wheel / 2][wheel % 2]);
    if (!e.active) continue;
    // Along the direction of travel: start >= 2 m before the excitation, end >= 2 m after.
    const double start = dir_ * a, end = dir_ * b;
    const double exc_first = std::min(dir_ * e.first, dir_ * e.last), exc_last = std::max(dir_ * e.first, dir_ * e.last);
    if (exc_first - start < 2.0 - 1e-9 || end - exc_last < 2.0 - 1e-9) {
      return Status::Error("distance = " + fmt_num(p_.distance) + " m: the " + names[wheel / 2][wheel % 2] +
                           " runs from x = " + fmt_num(a) + " m to " + fmt_num(b) +
                           " m but its excitation spans x = " + fmt_num(e.first) + " to " + fmt_num(e.last) +
                           " m; the run must start at least 2 m before it and end at least 2 m after it");
    }
  }
  return Status::Ok();
}

void Run::assemble() {
  using Triplet = Eigen::Triplet<double>;
  std::vector<Triplet> tk, tc, tm;
  auto copy = [](const SparseMat& s, std::vector<Triplet>& t) {
    for (int k = 0; k < s.outerSize(); ++k)
      for (SparseMat::InnerIterator it(s, k); it; ++it) t.emplace_back(it.row(), it.col(), it.value());
  };
  copy(track_.K, tk);
  copy(track_.C, tc);
  copy(track_.M, tm);
  for (int i = 0; i < kVehicleDofs; ++i) {
    for (int j = 0; j < kVehicleDofs; ++j) {
      if (vehicle_.K(i, j) != 0) tk.emplace_back(nt_ + i, nt_ + j, vehicle_.K(i, j));
      if (vehicle_.C(i, j) != 0) tc.emplace_back(nt_ + i, nt_ + j, vehicle_.C(i, j));
      if (vehicle_.M(i, j) != 0) tm.emplace_back(nt_ + i, nt_ + j, vehicle_.M(i, j));
    }
  }
  K_.resize(n_, n_);
  C_.resize(n_, n_);
  M_.resize(n_, n_);
  K_.setFromTriplets(tk.begin(), tk.end());
  C_.setFromTriplets(tc.begin(), tc.end());
  M_.setFromTriplets(tm.begin(), tm.end());
  f_ext_.setZero(n_);
  f_ext_.tail(kVehicleDofs) = vehicle_.gravity;
}

Status Run::factorise(const SparseMat& a, Cholesky& chol, const char* what) {
  chol.compute(a);
  ++factorisations_;
  if (chol.info() != Eigen::Success) {
    return Status::Error(std::string("CHOLMOD could not factorise the ") + what + " (not positive definite)");
  }
  return Status::Ok();
}

Status Run::contact_at(int wheel, double t, const std::vector<int>& local_of, double matrix_stiffness,
                       InterfaceContact& c, RailPoint& rp) const {
  const double x = wheel_x(wheel, t);
  rp = track_.rail_point(wheel % 2, x);
  c.terms.clear();
  for (int k = 0; k < 4; ++k) {
    const int local = local_of[rp.dofs[k]];
    if (local < 0) return Status::Error("internal: rail DOF outside the interface set at x = " + fmt_num(x) + " m");
    c.terms.emplace_back(local, rp.weights[k]);
  }
  c.terms.emplace_back(local_of[wheel_dof(wheel, false)], -1.0);
  c.terms.emplace_back(local_of[wheel_dof(wheel, true)], -lateral(wheel));
  c.offset = ex_.wheel[wheel / 2][wheel % 2].at(x);
  c.series_compliance = rp.local_compliance;
  c.matrix_stiffness = matrix_stiffness;
  return Status::Ok();
}

// Static equilibrium at t = 0: the structure plus linear contact springs (so that the
// vehicle is supported) is factorised once; the true contact law and the void springs are
// then solved on the interface DOFs like a time step.
Status Run::static_equilibrium(Vec& u0, double q0[4], std::vector<char>& closed0, std::vector<double>& g0,
                               InterfaceResult& init) {
  const double k_spring = law_.linear_stiffness();
  std::vector<int> dofs;
  RailPoint rps[4];
  for (int wheel = 0; wheel < 4; ++wheel) {
    rps[wheel] = track_.rail_point(wheel % 2, wheel_x(wheel, 0));
    for (int d : rps[wheel].dofs) dofs.push_back(d);
    dofs.push_back(wheel_dof(wheel, false));
    dofs.push_back(wheel_dof(wheel, true));
  }
  for (int d : track_.void_dofs) dofs.push_back(d);
  std::sort(dofs.begin(), dofs.end());
  dofs.erase(std::unique(dofs.begin(), dofs.end()), dofs.end());
  std::vector<int> local_of(n_, -1);
  for (size_t i = 0; i < dofs.size(); ++i) local_of[dofs[i]] = static_cast<int>(i);

  std::vector<InterfaceContact> contacts(4);
  for (int wheel = 0; wheel < 4; ++wheel) {
    RAILCM_RETURN_IF_ERROR(contact_at(wheel, 0, local_of, k_spring, contacts[wheel], rps[wheel]));
  }
  // A = K + sum k b b^T.
  std::vector<Eigen::Triplet<double>> tr;
  for (int wheel = 0; wheel < 4; ++wheel) {
    std::vector<std::pair<int, double>> b;
    for (int k = 0; k < 4; ++k) b.emplace_back(rps[wheel].dofs[k], rps[wheel].weights[k]);
    b.emplace_back(wheel_dof(wheel, false), -1.0);
    b.emplace_back(wheel_dof(wheel, true), -lateral(wheel));
    for (const auto& [i, ci] : b)
      for (const auto& [j, cj] : b) tr.emplace_back(i, j, k_spring * ci * cj);
  }
  SparseMat springs(n_, n_);
  springs.setFromTriplets(tr.begin(), tr.end());
  const SparseMat a = K_ + springs;
  Cholesky chol;
  RAILCM_RETURN_IF_ERROR(factorise(a, chol, "static stiffness matrix"));
  const int m = static_cast<int>(dofs.size());
  Mat e = Mat::Zero(n_, m);
  for (int i = 0; i < m; ++i) e(dofs[i], i) = 1;
  const Mat z = chol.solve(e);
  Mat z_ii(m, m);
  for (int i = 0; i < m; ++i) z_ii.row(i) = z.row(dofs[i]);
  const Vec ustar = chol.solve(f_ext_);
  Vec us_i(m);
  for (int i = 0; i < m; ++i) us_i[i] = ustar[dofs[i]];

  std::vector<InterfaceVoid> voids;
  for (size_t j = 0; j < track_.void_dofs.size(); ++j) {
    InterfaceVoid v;
    v.local = local_of[track_.void_dofs[j]];
    v.stiffness = track_.void_k[j];
    v.constant = -track_.void_k[j] * p_.void_depth;
    v.depth = p_.void_depth;
    voids.push_back(v);
  }
  InterfaceSolver solver;
  solver.reset(z_ii, 1.0, &law_);
  InterfaceResult res;
  res.phi.assign(4, p_.static_wheel_load() - k_spring * law_.static_compression());
  res.closed.assign(voids.size(), 0);
  solver.solve(us_i, contacts, voids, res);
  if (!res.converged) return Status::Error("the static equilibrium at t = 0 did not converge");
  u0 = ustar;
  for (const auto& [local, value] : res.y) u0 += value * z.col(local);
  for (int wheel = 0; wheel < 4; ++wheel) q0[wheel] = res.force[wheel];
  closed0 = res.closed;
  g0 = res.void_force;
  init = res;
  return Status::Ok();
}

Status Run::execute(SimResult& out) {
  const Clock::time_point start = Clock::now();
  RAILCM_RETURN_IF_ERROR(p_.validate());
  if (p_.sensor_lateral < -kPlainSleeperLength / 2 || p_.sensor_lateral > kPlainSleeperLength / 2) {
    return Status::Error("sensor_lateral = " + fmt_num(p_.sensor_lateral) + " m is off the sleeper (|y| <= " +
                         fmt_num(kPlainSleeperLength / 2) + " m)");
  }
  RAILCM_RETURN_IF_ERROR(build_track_model(p_, track_));
  dir_ = p_.direction();
  vehicle_ = build_vehicle_model(p_.vehicle, dir_);
  nt_ = track_.n_dofs;
  n_ = nt_ + kVehicleDofs;
  // The bogie's travel is centred on the instrumented sleeper (the measurement's 10 m window).
  x_bogie0_ = p_.sensor_position - dir_ * p_.distance / 2;
  const double duration = p_.distance / p_.speed;
  const double dt = p_.time_step;
  // Compared in double before the cast: speed = 1e-300 m/s passes validation (> 0) and needs
  // more steps than an int holds.
  const double steps_needed = std::ceil(duration / dt - 1e-9);
  if (!(steps_needed <= p_.limits.max_steps)) {
    return Status::Error("the run needs " + fmt_num(steps_needed) + " time steps, above max_steps = " +
                         fmt_num(p_.limits.max_steps) + " (raise time_step or max_steps, or shorten distance)");
  }
  const int steps = static_cast<int>(steps_needed);
  RAILCM_RETURN_IF_ERROR(check_layout(steps * dt));
  assemble();

  // Static start.
  Vec u;
  double q0[4];
  std::vector<char> closed;
  std::vector<double> g_static;
  InterfaceResult static_res;
  RAILCM_RETURN_IF_ERROR(static_equilibrium(u, q0, closed, g_static, static_res));
  RAILCM_RETURN_IF_ERROR(check_clock(start));

  // HHT-alpha constants and the effective matrix.
  const double alpha = p_.hht_alpha;
  const double beta = 0.25 * (1 - alpha) * (1 - alpha), gamma = 0.5 - alpha;
  const double a0 = 1 / (beta * dt * dt), a1 = gamma / (beta * dt), a2 = 1 / (beta * dt), a3 = 1 / (2 * beta) - 1;
  const double s = 1 + alpha;
  const SparseMat keff = a0 * M_ + (s * a1) * C_ + s * K_;
  Cholesky chol;
  RAILCM_RETURN_IF_ERROR(factorise(keff, chol, "effective dynamic matrix"));

  // Interface set: rail DOFs the wheels pass over, wheel DOFs, void DOFs.
  std::vector<int> dofs;
  for (int wheel = 0; wheel < 4; ++wheel) {
    const double xa = wheel_x(wheel, 0), xb = wheel_x(wheel, steps * dt);
    const RailPoint pa = track_.rail_point(wheel % 2, std::min(xa, xb));
    const RailPoint pb = track_.rail_point(wheel % 2, std::max(xa, xb));
    for (int e = pa.element; e <= pb.element + 1 && e + 1 < static_cast<int>(track_.rail_x.size()); ++e) {
      for (int node : {e, e + 1}) {
        dofs.push_back(track_.rail_dof[wheel % 2][node]);
        dofs.push_back(track_.rail_dof[wheel % 2][node] + 1);
      }
    }
    dofs.push_back(wheel_dof(wheel, false));
    dofs.push_back(wheel_dof(wheel, true));
  }
  for (int d : track_.void_dofs) dofs.push_back(d);
  std::sort(dofs.begin(), dofs.end());
  dofs.erase(std::unique(dofs.begin(), dofs.end()), dofs.end());
  const int m = static_cast<int>(dofs.size());
  const double interface_bytes = 8.0 * n_ * m;
  if (interface_bytes > kMaxInterfaceBytes) {
    return Status::Error("element_length = " + fmt_num(p_.element_length) + " m over distance = " +
                         fmt_num(p_.distance) + " m needs " + fmt_num(std::round(interface_bytes / 1048576)) +
                         " MB of interface columns, above " + fmt_num(kMaxInterfaceBytes / 1048576) +
                         " MB (coarsen element_length or shorten distance)");
  }
  std::vector<int> local_of(n_, -1);
  for (int i = 0; i < m; ++i) local_of[dofs[i]] = i;
  Mat z;
  {
    Mat e = Mat::Zero(n_, m);
    for (int i = 0; i < m; ++i) e(dofs[i], i) = 1;
    z = chol.solve(e);
  }
  Mat z_ii(m, m);
  for (int i = 0; i < m; ++i) z_ii.row(i) = z.row(dofs[i]);
  RAILCM_RETURN_IF_ERROR(check_clock(start));

  // Outputs.
  const int ns = static_cast<int>(track_.sleeper_x.size());
  out = SimResult();
  out.time_step = dt;
  out.t.resize(steps + 1);
  out.x_lead.resize(steps + 1);
  out.contact_force.resize(steps + 1, 4);
  out.wheel_displacement.resize(steps + 1, 4);
  out.rail_displacement.resize(steps + 1, 4);
  out.sleeper_displacement.resize(steps + 1, ns);
  out.sensor_u.resize(steps + 1);
  out.sensor_v.resize(steps + 1);
  out.sensor_a.resize(steps + 1);
  const int sensor = track_.sensor_dof();
  std::vector<int> seat_dofs(ns);
  for (int j = 0; j < ns; ++j) seat_dofs[j] = track_.sleeper_dof[j][track_.seat_node[j][0]];

  Vec v = Vec::Zero(n_), a = Vec::Zero(n_);
  auto record = [&](int k, double t, const double q[4], const RailPoint rp[4]) {
    out.t[k] = t;
    out.x_lead[k] = wheel_x(0, t);
    for (int wheel = 0; wheel < 4; ++wheel) {
      out.contact_force(k, wheel) = q[wheel];
      out.wheel_displacement(k, wheel) = u[wheel_dof(wheel, false)] + lateral(wheel) * u[wheel_dof(wheel, true)];
      double w = -rp[wheel].local_compliance * q[wheel];
      for (int i = 0; i < 4; ++i) w += rp[wheel].weights[i] * u[rp[wheel].dofs[i]];
      out.rail_displacement(k, wheel) = w;
    }
    for (int j = 0; j < ns; ++j) out.sleeper_displacement(k, j) = u[seat_dofs[j]];
    out.sensor_u[k] = u[sensor];
    out.sensor_v[k] = v[sensor];
    out.sensor_a[k] = a[sensor];
  };
  RailPoint rps[4];
  for (int wheel = 0; wheel < 4; ++wheel) rps[wheel] = track_.rail_point(wheel % 2, wheel_x(wheel, 0));
  record(0, 0.0, q0, rps);
  for (int wheel = 0; wheel < 4; ++wheel) out.static_wheel_load[wheel] = q0[wheel];

  // Interface forces of the current state as a full vector (for HHT's -alpha P_n term).
  Vec p_iface = Vec::Zero(n_);
  for (int wheel = 0; wheel < 4; ++wheel) {
    for (int i = 0; i < 4; ++i) p_iface[rps[wheel].dofs[i]] -= q0[wheel] * rps[wheel].weights[i];
    p_iface[wheel_dof(wheel, false)] += q0[wheel];
    p_iface[wheel_dof(wheel, true)] += q0[wheel] * lateral(wheel);
  }
  for (size_t j = 0; j < track_.void_dofs.size(); ++j) p_iface[track_.void_dofs[j]] += g_static[j];
  std::vector<int> touched;
  for (int i = 0; i < n_; ++i)
    if (p_iface[i] != 0) touched.push_back(i);

  InterfaceSolver solver;
  solver.reset(z_ii, s, &law_);
  InterfaceResult res;
  res.phi.assign(q0, q0 + 4);
  res.closed = closed;
  std::vector<InterfaceContact> contacts(4);
  std::vector<InterfaceVoid> voids(track_.void_dofs.size());
  for (size_t j = 0; j < voids.size(); ++j) {
    voids[j].local = local_of[track_.void_dofs[j]];
    voids[j].stiffness = track_.void_k[j] + track_.void_c[j] * a1;
    voids[j].depth = p_.void_depth;
  }

  Vec rhs(n_), x1(n_), x2(n_), ustar(n_), u_next(n_), a_next(n_), us_i(m);
  for (int k = 0; k < steps; ++k) {
    const double t1 = (k + 1) * dt;
    // Known part of the HHT equation.
    x1 = a0 * u + a2 * v + a3 * a;
    x2 = s * (a1 * u + (gamma / beta - 1) * v + dt * (gamma / (2 * beta) - 1) * a) + alpha * v;
    rhs = f_ext_ - alpha * p_iface;
    rhs.noalias() += M_ * x1;
    rhs.noalias() += C_ * x2;
    rhs.noalias() += alpha * (K_ * u);
    ustar = chol.solve(rhs);
    for (int i = 0; i < m; ++i) us_i[i] = ustar[dofs[i]];
    for (int wheel = 0; wheel < 4; ++wheel) {
      RAILCM_RETURN_IF_ERROR(contact_at(wheel, t1, local_of, 0.0, contacts[wheel], rps[wheel]));
    }
    for (size_t j = 0; j < voids.size(); ++j) {
      const int d = track_.void_dofs[j];
      const double nu = -a1 * u[d] + (1 - gamma / beta) * v[d] + dt * (1 - gamma / (2 * beta)) * a[d];
      voids[j].constant = -track_.void_k[j] * p_.void_depth - track_.void_c[j] * nu;
    }
    solver.solve(us_i, contacts, voids, res);
    out.newton_iterations += res.newton_iterations;
    if (!res.converged) ++out.unconverged_steps;
    u_next = ustar;
    for (const auto& [local, value] : res.y) u_next += (s * value) * z.col(local);
    a_next = a0 * (u_next - u) - a2 * v - a3 * a;
    v += dt * ((1 - gamma) * a + gamma * a_next);
    a = a_next;
    u = u_next;
    // Interface forces of the new state.
    for (int i : touched) p_iface[i] = 0;
    touched.clear();
    for (const auto& [local, value] : res.y) {
      p_iface[dofs[local]] += value;
      touched.push_back(dofs[local]);
    }
    // res.phi are the contact forces here (no contact spring inside the dynamic matrix).
    double q[4];
    for (int wheel = 0; wheel < 4; ++wheel) q[wheel] = res.force[wheel];
    record(k + 1, t1, q, rps);
    if ((k & 63) == 63) RAILCM_RETURN_IF_ERROR(check_clock(start));
    RAILCM_RETURN_IF_ERROR(check_stop(stop_));  // one relaxed atomic load a step
  }

  // The sensor's view.
  SensorChain chain;
  chain.rate = p_.output_rate;
  chain.cutoff = p_.antialias_cutoff_value();
  const double fs = 1 / dt;
  out.output_rate = p_.output_rate;
  Vec t_out, y;
  RAILCM_RETURN_IF_ERROR(sensor_measurement(out.sensor_u, fs, chain, out.out_t, out.out_u));
  RAILCM_RETURN_IF_ERROR(sensor_measurement(out.sensor_v, fs, chain, t_out, out.out_v));
  RAILCM_RETURN_IF_ERROR(sensor_measurement(out.contact_force.col(kLeadingCrossingWheel), fs, chain, t_out, out.out_q1));
  RAILCM_RETURN_IF_ERROR(sensor_measurement(out.contact_force.col(kTrailingCrossingWheel), fs, chain, t_out, out.out_q2));
  chain.range = p_.sensor_range;
  RAILCM_RETURN_IF_ERROR(sensor_measurement(out.sensor_a, fs, chain, t_out, y));
  out.out_a.resize(y.size());
  for (Eigen::Index i = 0; i < y.size(); ++i) out.out_a[i] = static_cast<float>(y[i]);
  out.out_x_lead.resize(out.out_t.size());
  for (Eigen::Index i = 0; i < out.out_t.size(); ++i) out.out_x_lead[i] = wheel_x(0, out.out_t[i]);

  out.steps = steps;
  out.dofs = n_;
  out.interface_dofs = m;
  out.factorisations = factorisations_;
  out.sensor_sleeper = track_.sensor_sleeper;
  out.sleeper_x = track_.sleeper_x;
  out.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return Status::Ok();
}

}  // namespace

Status simulate(const SimParams& params, const SimExcitation& excitation, SimResult& result, const StopToken* stop) {
  Run run(params, excitation, stop);
  return run.execute(result);
}

Status simulate(const SimParams& params, SimResult& result, const StopToken* stop) {
  RAILCM_RETURN_IF_ERROR(params.validate());
  SimExcitation excitation;
  RAILCM_RETURN_IF_ERROR(make_dip_excitation(params, excitation));
  return simulate(params, excitation, result, stop);
}

}  // namespace railcm::sim
