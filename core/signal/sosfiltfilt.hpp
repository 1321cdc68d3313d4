// Zero-phase filtering with second-order sections, exactly as scipy.signal.sosfiltfilt.
#pragma once

#include <Eigen/Core>

#include "core/eigen_types.hpp"
#include "core/signal/butterworth.hpp"
#include "core/status.hpp"

namespace railcm {

// Steady-state section states for a unit step, one row (z0, z1) per section
// (scipy.signal.sosfilt_zi). Needs a0 = 1 and no section with a pole at z = 1.
using SosStates = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
Status sosfilt_zi(const SosMatrix& sos, SosStates& zi);

// SciPy's default: 3 * (2*n_sections + 1 - min(#(b2==0), #(a2==0))).
int sosfiltfilt_padlen(const SosMatrix& sos);

// Equals scipy.signal.sosfiltfilt(sos, x) with default padtype='odd' and padlen, including
// sosfilt_zi initial conditions. Error when x.size() <= padlen (message states both numbers).
// y may alias x. Works in a per-thread buffer of x.size() + 2*padlen (scratch.hpp); the
// sections run in place over it (direct form II transposed, as SciPy's sosfilt, up to four
// sections per sweep), forward then backward.
Status sosfiltfilt(const SosMatrix& sos, ConstVecRef x, Vec& y);

// sosfiltfilt for an x whose first `rest` samples are zero (a record brought to rest and
// extended by zeros), without running the sections over them: y gets x.size() - rest samples,
// equal bit for bit to sosfiltfilt(sos, x)[rest:]. (From a zero state zeros filter to zeros, so
// the forward pass may start where the data start; the backward pass stops there, its outputs
// before it being dropped.) Error when a sample of x[0, rest) is not zero.
Status sosfiltfilt_after_rest(const SosMatrix& sos, ConstVecRef x, Eigen::Index rest, Vec& y);

}  // namespace railcm
