#include "core/signal/sosfiltfilt.hpp"
#include "core/signal/memory_events.hpp"

#include <algorithm>
#include <string>

#include "core/format.hpp"
#include "core/signal/scratch.hpp"

namespace railcm {
namespace {

// Sections s0 .. s0+Block-1 over data[0], data[step], ... (n samples), in place, each sample
// passing through the block's sections in turn (direct form II transposed, as SciPy's _sosfilt:
// the same operations in the same order, so results agree with SciPy's loop to the bit). One
// sweep per block rather than per section lets the processor overlap the sections' otherwise
// latency-bound recursions.
template <int Block>
void run_sections(const double* sos, const double* zi, double v0, Eigen::Index s0, double* data,
                  Eigen::Index step, Eigen::Index n) {
  double b0[Block], b1[Block], b2[Block], a1[Block], a2[Block], z0[Block], z1[Block];
  for (int k = 0; k < Block; ++k) {
    const double* c = sos + 6 * (s0 + k);
    b0[k] = c[0], b1[k] = c[1], b2[k] = c[2], a1[k] = c[4], a2[k] = c[5];
    z0[k] = zi[2 * (s0 + k)] * v0;
    z1[k] = zi[2 * (s0 + k) + 1] * v0;
  }
  for (Eigen::Index i = 0; i < n; ++i, data += step) {
    double v = *data;
    for (int k = 0; k < Block; ++k) {
      const double out = b0[k] * v + z0[k];
      z0[k] = b1[k] * v - a1[k] * out + z1[k];
      z1[k] = b2[k] * v - a2[k] * out;
      v = out;
    }
    *data = v;
  }
}

// All sections over the buffer, in blocks of up to four, starting from zi * v0.
void run_cascade(const SosMatrix& sos, const SosStates& zi, double v0, double* data,
                 Eigen::Index step, Eigen::Index n) {
  const Eigen::Index sections = sos.rows();
  for (Eigen::Index s0 = 0; s0 < sections; s0 += 4) {
    switch (std::min<Eigen::Index>(4, sections - s0)) {
      case 4:
        run_sections<4>(sos.data(), zi.data(), v0, s0, data, step, n);
        break;
      case 3:
        run_sections<3>(sos.data(), zi.data(), v0, s0, data, step, n);
        break;
      case 2:
        run_sections<2>(sos.data(), zi.data(), v0, s0, data, step, n);
        break;
      default:
        run_sections<1>(sos.data(), zi.data(), v0, s0, data, step, n);
        break;
    }
  }
}

Status check_sos(const SosMatrix& sos) {
  if (sos.rows() == 0) return Status::Error("sos has no sections");
  for (Eigen::Index s = 0; s < sos.rows(); ++s) {
    if (sos(s, 3) != 1.0) {
      return Status::Error("sos row " + std::to_string(s) + " has a0 = " + fmt_num(sos(s, 3)) +
                           "; sections must be normalised to a0 = 1 (as SciPy requires)");
    }
  }
  return Status::Ok();
}

}  // namespace

Status sosfilt_zi(const SosMatrix& sos, SosStates& zi) {
  RAILCM_RETURN_IF_ERROR(check_sos(sos));
  zi.resize(sos.rows(), 2);
  double scale = 1.0;
  for (Eigen::Index s = 0; s < sos.rows(); ++s) {
    const double b0 = sos(s, 0), b1 = sos(s, 1), b2 = sos(s, 2);
    const double a1 = sos(s, 4), a2 = sos(s, 5);
    // lfilter_zi: solve (I - companion(a)^T) zi = b[1:] - a[1:] b0 for the 2x2 case.
    const double denominator = 1.0 + a1 + a2;
    if (denominator == 0.0) {
      return Status::Error("sos row " + std::to_string(s) +
                           " has a pole at z = 1, so it has no steady state for a step");
    }
    const double r0 = b1 - a1 * b0, r1 = b2 - a2 * b0;
    const double z0 = (r0 + r1) / denominator;
    zi(s, 0) = scale * z0;
    zi(s, 1) = scale * (r1 - a2 * z0);
    scale *= (b0 + b1 + b2) / denominator;
  }
  return Status::Ok();
}

int sosfiltfilt_padlen(const SosMatrix& sos) {
  const int sections = static_cast<int>(sos.rows());
  const int b2_zero = static_cast<int>((sos.col(2).array() == 0.0).count());
  const int a2_zero = static_cast<int>((sos.col(5).array() == 0.0).count());
  return 3 * (2 * sections + 1 - std::min(b2_zero, a2_zero));
}

namespace {

// The zero-phase filter of x over its odd extension, run from extension sample `skip` on in
// both directions (the first `skip` samples of the extension must be zero); y gets the
// outputs from x's sample `first` on.
Status filter_both_ways(const SosMatrix& sos, ConstVecRef x, Eigen::Index skip, Eigen::Index first, Vec& y) {
  SosStates zi;
  RAILCM_RETURN_IF_ERROR(sosfilt_zi(sos, zi));
  const Eigen::Index n = x.size();
  const Eigen::Index edge = sosfiltfilt_padlen(sos);
  if (n <= edge) {
    return Status::Error("signal of " + std::to_string(n) +
                         " samples is too short for this filter: SciPy's padding needs more than " +
                         std::to_string(edge));
  }
  // Odd extension about the end samples (scipy.signal._arraytools.odd_ext).
  const Eigen::Index m = n + 2 * edge;
  ScratchLease lease(ScratchSlot::FilterSignal, sizeof(double) * m);
  if (!lease.data())
    return out_of_memory_status("sosfiltfilt: out of memory for " + std::to_string(n) + " samples");
  Eigen::Map<Vec> ext(lease.as<double>(), m);
  for (Eigen::Index i = 0; i < edge; ++i) ext[i] = 2.0 * x[0] - x[edge - i];
  ext.segment(edge, n) = x;
  for (Eigen::Index j = 0; j < edge; ++j) ext[edge + n + j] = 2.0 * x[n - 1] - x[n - 2 - j];

  // Over the zeros the forward pass would stay at the zero state and put out zeros.
  run_cascade(sos, zi, ext[0], ext.data() + skip, 1, m - skip);
  // The backward pass runs over the reversed forward output, i.e. from the last sample down.
  run_cascade(sos, zi, ext[m - 1], ext.data() + (m - 1), -1, m - skip);
  y = ext.segment(edge + first, n - first);
  return Status::Ok();
}

}  // namespace

Status sosfiltfilt(const SosMatrix& sos, ConstVecRef x, Vec& y) { return filter_both_ways(sos, x, 0, 0, y); }

Status sosfiltfilt_after_rest(const SosMatrix& sos, ConstVecRef x, Eigen::Index rest, Vec& y) {
  if (rest < 0 || rest > x.size()) {
    return Status::Error("rest = " + std::to_string(rest) + " must lie in [0, " + std::to_string(x.size()) + "]");
  }
  for (Eigen::Index i = 0; i < rest; ++i) {
    if (x[i] != 0.0) {
      return Status::Error("sample " + std::to_string(i) + " of the " + std::to_string(rest) +
                           " said to be at rest is " + fmt_num(x[i]) + ", not 0");
    }
  }
  // The odd extension of the left end is zero when x[0 .. edge] is, i.e. for rest > edge; then
  // the extension's first edge + rest samples are zero.
  const Eigen::Index edge = sosfiltfilt_padlen(sos);
  const Eigen::Index skip = rest > edge ? edge + rest : 0;
  return filter_both_ways(sos, x, skip, rest, y);
}

}  // namespace railcm
