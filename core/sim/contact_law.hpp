// Normal wheel-rail contact: Hertz, delta = G Q^(2/3) with G = 3.86 R^-0.115 1e-8 m/N^(2/3)
// (worn tread), or the paper's linearised Hertz, k = 1.5 P0^(1/3) / G, tangent to
// Hertz at the static wheel load P0. Both are unilateral: no compression, no force.
// A series flexibility c (the rail element's local flexibility at the contact point) can be
// added: the law then solves delta = delta_contact(Q) + c Q.
#pragma once

namespace railcm::sim {

class ContactLaw {
 public:
  // linear = false: Hertz; true: linearised at static_load.
  ContactLaw(bool linear, double wheel_radius, double static_load);

  // Force Q (N, >= 0) for the total compression delta (m) and series compliance c (m/N);
  // dq_ddelta receives dQ/d(delta).
  double force(double delta, double series_compliance, double& dq_ddelta) const;

  double hertz_constant() const { return g_; }       // G, m/N^(2/3)
  double linear_stiffness() const { return k_lin_; }  // N/m
  double static_compression() const { return delta0_; }  // Hertz delta at the static load

 private:
  bool linear_;
  double g_;
  double p0_;
  double k_lin_;
  double delta0_;
};

}  // namespace railcm::sim
