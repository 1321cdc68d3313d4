#include "core/signal/two_rate_integrate.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "core/clamped_cast.hpp"
#include "core/format.hpp"
#include "core/signal/filter_checks.hpp"

namespace railcm {
namespace {

// Low-rate samples added beyond the explicit extension: it already reaches integrate_fd's
// padding, so these only keep the transform's wrap-around off its far ends.
constexpr int kLowEndPadding = 64;

}  // namespace

int TwoRateIntegrator::split_padding() const {
  const double tau_split =
      1.0 / (2.0 * std::numbers::pi * split_frequency() * std::sin(std::numbers::pi / (2.0 * kSplitOrder)));
  // A whole number of low-rate samples, so that the decimated inverse transforms' grids pass
  // through the record's first sample.
  const auto samples = clamped_cast<Eigen::Index>(std::ceil(kSplitPaddingTimeConstants * tau_split * fs_), 0, 1 << 29);
  return static_cast<int>((samples + step_ - 1) / step_ * step_);
}

Status TwoRateIntegrator::below_every(Eigen::Index every, Eigen::Index first, Eigen::Index count, Vec& y) {
  if (full_.transform_length() % every == 0) {
    return full_.below_every(split_frequency(), kSplitOrder, static_cast<int>(every), first, count, y);
  }
  Vec all;  // a transform length the decimation does not divide: the full inverse, then every
  RAILCM_RETURN_IF_ERROR(full_.below(split_frequency(), kSplitOrder, first, (count - 1) * every + 1, all));
  y = Eigen::Map<const Vec, 0, Eigen::InnerStride<>>(all.data(), count, Eigen::InnerStride<>(every));
  return Status::Ok();
}

Status TwoRateIntegrator::prepare(ConstVecRef x, double fs, Eigen::Index step, int order) {
  record_.resize(0);
  RAILCM_RETURN_IF_ERROR(check_sampling_rate(fs));
  RAILCM_RETURN_IF_ERROR(check_filter_order(order));
  if (step < 2) return Status::Error("step = " + std::to_string(step) + " must be at least 2");
  if (x.size() < 2 * step) {
    return Status::Error("signal of " + std::to_string(x.size()) + " samples is too short to split at step " +
                         std::to_string(step) + ": it needs at least " + std::to_string(2 * step));
  }
  fs_ = fs, step_ = step, order_ = order;
  // The copy's end levels are fitted as for the highest cut-off integrate() accepts.
  RAILCM_RETURN_IF_ERROR(full_.prepare_padded(x, fs, 0.25 * split_frequency(), order, split_padding()));
  const Eigen::Index nodes = (x.size() - 1) / step + 1;
  RAILCM_RETURN_IF_ERROR(below_every(step, 0, nodes, low_));
  record_ = x;
  return Status::Ok();
}

Status TwoRateIntegrator::integrate(double f_highpass, Vec& displacement, Vec& velocity) {
  if (record_.size() == 0) return Status::Error("two-rate integration: nothing prepared");
  if (!(f_highpass > 0) || !(f_highpass <= 0.25 * split_frequency())) {
    return Status::Error("f_highpass = " + fmt_num(f_highpass) + " Hz must be > 0 and at most a quarter of the split at " +
                         fmt_num(split_frequency()) + " Hz");
  }
  const Eigen::Index n = record_.size(), step = step_;
  const int padding = split_padding();
  // The record extended as integrate_fd extends it for this cut-off (its end levels): the
  // transform of prepare() with its levels moved, or a new one for records shorter than the padding.
  const double left = integrate_end_level(record_, fs_, f_highpass, false);
  const double right = integrate_end_level(record_, fs_, f_highpass, true);
  if (padding <= n - 1) {
    RAILCM_RETURN_IF_ERROR(full_.move_end_levels(left, right));
  } else {
    RAILCM_RETURN_IF_ERROR(full_.prepare_padded(record_, fs_, f_highpass, order_, padding));
  }
  RAILCM_RETURN_IF_ERROR(full_.above(2, f_highpass, split_frequency(), kSplitOrder, displacement));
  RAILCM_RETURN_IF_ERROR(full_.above(1, f_highpass, split_frequency(), kSplitOrder, velocity));
  // The part below over the record and the padding on both sides, at every second sample when
  // step is even: then every position the reflections below map to is even.
  const Eigen::Index every = step % 2 == 0 ? 2 : 1;
  Vec below;
  RAILCM_RETURN_IF_ERROR(below_every(every, -padding, (n + 2 * padding + every - 1) / every, below));

  // The part below on the low-rate grid through sample 0, over the record and integrate_fd's
  // padding for this cut-off on each side: L applied to integrate_fd's extension. Within half
  // the split's padding of the record that is the transform's own result (exact to exp(-10) of
  // the mask); further out, integrate_fd's repeated odd reflections about moving centres, which
  // L maps onto the same reflections of the part below (L is zero-phase and keeps constants).
  const double level_left = full_.level_left(), level_right = full_.level_right();
  const Eigen::Index stretch = n - 1, reliable = padding / 2;
  auto slow_at = [&](Eigen::Index p) {  // L(extension) at full-rate position p
    double sign = 1, offset = 0;  // value = offset + sign * (part below at the mapped p)
    while (p < -reliable || p > n - 1 + reliable) {
      const bool right = p > n - 1;
      const Eigen::Index k = right ? p - (n - 1) : -p;
      const Eigen::Index r = (k - 1) / stretch;  // which reflected stretch
      const double centre = right ? level_right + static_cast<double>(r) * (level_right - level_left)
                                  : level_left + static_cast<double>(r) * (level_left - level_right);
      const Eigen::Index centre_at = right ? n - 1 + r * stretch : -r * stretch;
      offset += sign * 2.0 * centre, sign = -sign;
      p = 2 * centre_at - p;
    }
    return offset + sign * below[(p + padding) / every];
  };
  const Eigen::Index outer = (integrate_fd_padding(static_cast<int>(n), fs_, f_highpass, order_) + step - 1) / step;
  const Eigen::Index inner = (n - 1) / step + 2;  // nodes 0 .. inner - 1 cover [0, n - 1]
  Vec slow(outer + inner + outer);
  for (Eigen::Index m = 0; m < slow.size(); ++m) slow[m] = slow_at((m - outer) * step);

  // Its integrals at the low rate (the far ends, 20 tau from the record, padded a little more),
  // and their derivatives.
  Vec u, v, a;
  {
    SpectralIntegrator low;
    RAILCM_RETURN_IF_ERROR(low.prepare_padded(slow, low_rate(), f_highpass, order_, kLowEndPadding, static_cast<int>(step)));
    RAILCM_RETURN_IF_ERROR(low.integrate(2, f_highpass, u));
    RAILCM_RETURN_IF_ERROR(low.integrate(1, f_highpass, v));
    RAILCM_RETURN_IF_ERROR(low.integrate(0, f_highpass, a));
  }
  const Eigen::Index extra = outer;
  // Cubic Hermite on each interval between nodes: value and derivative at both ends.
  const double h = static_cast<double>(step) / fs_;  // s between nodes
  std::vector<double> h00(step), h10(step), h01(step), h11(step);
  for (Eigen::Index r = 0; r < step; ++r) {
    const double s = static_cast<double>(r) / static_cast<double>(step), s2 = s * s, s3 = s2 * s;
    h00[r] = 2 * s3 - 3 * s2 + 1, h10[r] = (s3 - 2 * s2 + s) * h, h01[r] = 3 * s2 - 2 * s3, h11[r] = (s3 - s2) * h;
  }
  for (Eigen::Index j0 = 0, i = extra; j0 < n; j0 += step, ++i) {
    const Eigen::Index count = std::min(step, n - j0);
    double* du = displacement.data() + j0;
    double* dv = velocity.data() + j0;
    const double u0 = u[i], u1 = u[i + 1], v0 = v[i], v1 = v[i + 1], a0 = a[i], a1 = a[i + 1];
    for (Eigen::Index r = 0; r < count; ++r) {
      du[r] += h00[r] * u0 + h10[r] * v0 + h01[r] * u1 + h11[r] * v1;
      dv[r] += h00[r] * v0 + h10[r] * a0 + h01[r] * v1 + h11[r] * a1;
    }
  }
  return Status::Ok();
}

}  // namespace railcm
