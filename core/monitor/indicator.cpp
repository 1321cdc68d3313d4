#include "core/monitor/indicator.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/format.hpp"
#include "core/signal/integrate.hpp"
#include "core/signal/zero_phase.hpp"

namespace railcm {

namespace {

Status check_band(double fs, double speed, double lambda_long, double lambda_short) {
  if (!(speed > 0) || !std::isfinite(speed)) return Status::Error("speed = " + fmt_num(speed) + " m/s must be > 0");
  if (!(lambda_short > 0) || !std::isfinite(lambda_short)) {
    return Status::Error("lambda2 = " + fmt_num(lambda_short) + " m must be > 0");
  }
  if (!(lambda_long > lambda_short) || !std::isfinite(lambda_long)) {
    return Status::Error("lambda1 = " + fmt_num(lambda_long) + " m must be greater than lambda2 = " +
                         fmt_num(lambda_short) + " m");
  }
  if (fs > 0 && speed / lambda_short >= fs / 2) {
    return Status::Error("band edge speed/lambda2 = " + fmt_num(speed / lambda_short) + " Hz is at or above the Nyquist frequency " +
                         fmt_num(fs / 2) + " Hz (speed " + fmt_num(speed) + " m/s, lambda2 " + fmt_num(lambda_short) + " m)");
  }
  return Status::Ok();
}

}  // namespace

Status indicator_signal(ConstVecRef accel, double fs, double speed, double lambda_long, double lambda_short,
                        Response gamma, int order, Vec& response) {
  RAILCM_RETURN_IF_ERROR(check_band(fs, speed, lambda_long, lambda_short));
  const double f_low = speed / lambda_long;
  const double f_high = speed / lambda_short;
  Vec band;
  RAILCM_RETURN_IF_ERROR(bandpass(accel, fs, f_low, f_high, order, band));
  if (gamma == Response::Acceleration) {
    response = std::move(band);
    return Status::Ok();
  }
  const int times = gamma == Response::Displacement ? 2 : 1;
  return integrate_fd(band, fs, times, 0.5 * f_low, order, response);
}

namespace {

// Samples [i0, i1) with t0 <= i / fs < t1.
Status window_samples(Eigen::Index size, double fs, double t0, double t1, Eigen::Index& i0, Eigen::Index& i1) {
  if (!(t1 > t0)) return Status::Error("t1 = " + fmt_num(t1) + " s must be greater than t0 = " + fmt_num(t0) + " s");
  const double n = static_cast<double>(size);
  const double first = std::isfinite(t0) ? std::clamp(std::ceil(t0 * fs - 1e-9), 0.0, n) : 0.0;
  const double last = std::isfinite(t1) ? std::clamp(std::ceil(t1 * fs - 1e-9), 0.0, n) : n;
  if (!(last > first)) {
    return Status::Error("window [" + fmt_num(t0) + ", " + fmt_num(t1) + ") s holds no sample of the " +
                         fmt_num(n / fs) + " s signal");
  }
  i0 = static_cast<Eigen::Index>(first), i1 = static_cast<Eigen::Index>(last);
  return Status::Ok();
}

double rms(ConstVecRef x) { return std::sqrt(x.squaredNorm() / static_cast<double>(x.size())); }

}  // namespace

Status windowed_rms(ConstVecRef x, double fs, double t0, double t1, double& value) {
  Eigen::Index i0 = 0, i1 = 0;
  RAILCM_RETURN_IF_ERROR(window_samples(x.size(), fs, t0, t1, i0, i1));
  value = rms(x.segment(i0, i1 - i0));
  return Status::Ok();
}

Status indicator(ConstVecRef accel, double fs, double speed, double lambda_long, double lambda_short,
                 Response gamma, double t0, double t1, double& value) {
  Indicators all;
  RAILCM_RETURN_IF_ERROR(indicators(accel, fs, speed, lambda_long, lambda_short, t0, t1, all));
  value = gamma == Response::Displacement ? all.u : gamma == Response::Velocity ? all.v : all.a;
  return Status::Ok();
}

Status indicators(ConstVecRef accel, double fs, double speed, double lambda_long, double lambda_short, double t0,
                  double t1, Indicators& values) {
  RAILCM_RETURN_IF_ERROR(check_band(fs, speed, lambda_long, lambda_short));
  Eigen::Index i0 = 0, i1 = 0;
  if (const Status w = window_samples(accel.size(), fs, t0, t1, i0, i1); !w.ok()) {
    Vec band;  // a signal too short for the band-pass is the first thing to report
    RAILCM_RETURN_IF_ERROR(bandpass(accel, fs, speed / lambda_long, speed / lambda_short, kIndicatorOrder, band));
    return w;
  }
  // Only the window counts, so only the window and a margin are processed: the chain's
  // slowest response (the integration's high-pass at half the lower band edge; the band-pass
  // decays faster) falls by exp(-kMarginTimeConstants) across the margin, so the result equals
  // the whole signal's to rounding, at a fraction of the cost on a long record.
  const double f_integration = 0.5 * speed / lambda_long;
  const double tau = 1.0 / (2.0 * std::numbers::pi * f_integration * std::sin(std::numbers::pi / (2.0 * kIndicatorOrder)));
  // Clamped as a double first: at absurd speeds the margin exceeds any index.
  const double margin_samples = std::ceil(kMarginTimeConstants * tau * fs);
  const Eigen::Index margin = margin_samples < static_cast<double>(accel.size())
                                  ? static_cast<Eigen::Index>(margin_samples)
                                  : accel.size();
  const Eigen::Index s0 = std::max<Eigen::Index>(0, i0 - margin);
  const Eigen::Index s1 = std::min<Eigen::Index>(accel.size(), i1 + margin);
  Vec band, integrated;
  RAILCM_RETURN_IF_ERROR(bandpass(accel.segment(s0, s1 - s0), fs, speed / lambda_long, speed / lambda_short,
                                  kIndicatorOrder, band));
  values.a = rms(band.segment(i0 - s0, i1 - i0));
  SpectralIntegrator integrator;  // one transform for both integrals
  RAILCM_RETURN_IF_ERROR(integrator.prepare(band, fs, f_integration, kIndicatorOrder));
  RAILCM_RETURN_IF_ERROR(integrator.integrate(1, f_integration, integrated));
  values.v = rms(integrated.segment(i0 - s0, i1 - i0));
  RAILCM_RETURN_IF_ERROR(integrator.integrate(2, f_integration, integrated));
  values.u = rms(integrated.segment(i0 - s0, i1 - i0));
  return Status::Ok();
}

Status parse_response(const std::string& text, Response& gamma) {
  if (text == "u" || text == "displacement") return gamma = Response::Displacement, Status::Ok();
  if (text == "v" || text == "velocity") return gamma = Response::Velocity, Status::Ok();
  if (text == "a" || text == "acceleration") return gamma = Response::Acceleration, Status::Ok();
  return Status::Error("gamma = '" + text + "' must be 'u', 'v' or 'a'");
}

}  // namespace railcm
