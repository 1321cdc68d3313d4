// Real FFT through FFTW3, numpy.fft's conventions: rfft unnormalised, irfft divides by n, so
// irfft(rfft(x), n) == x. Plans are made once per length (FFTW_ESTIMATE, under a mutex) and
// cached for the life of the process; for the ladder's lengths from 1024 to 65,536 (below) the
// plan is the one timed once and kept in core/signal/fftw_wisdom.txt (scripts/make-fftw-wisdom),
// so that every process makes the same plans and no process spends time on timing them.
// Transforms run on per-thread scratch buffers with FFTW's new-array execute, so any number of
// threads may transform at once.
// FFTW's planner is not thread-safe: other code in the process should plan through here too.
#pragma once

#include <Eigen/Core>
#include <complex>

#include "core/eigen_types.hpp"
#include "core/status.hpp"

namespace railcm {

using ComplexVec = Eigen::VectorXcd;

// True when FFTW took the compiled-in wisdom (false with an FFTW other than the one it was made
// with: the plans are then all estimated).
bool fft_wisdom_loaded();

// Smallest 2^a 3^b 5^c 7^d >= n (1 for n <= 1); -1 if that exceeds INT_MAX.
int fft_fast_length(int n);

// Smallest length >= n on a coarse ladder 2^k x {1, 9/8, 5/4, 3/2, 7/4} (all fast for FFTW),
// at most 20 % above n. Callers free to pad (frequency-domain integration) use it so that
// recordings of many different lengths share a few dozen cached plans instead of one each.
int fft_plan_length(int n);

// spectrum[k] = sum_j x[j] exp(-2 pi i j k / n), k = 0..n/2 (n = x.size() >= 1).
Status rfft(ConstVecRef x, ComplexVec& spectrum);

// Inverse of rfft for a real signal of n samples; spectrum.size() must be n/2 + 1. The
// imaginary parts of spectrum[0] (and of spectrum[n/2] for even n) are ignored.
Status irfft(const ComplexVec& spectrum, int n, Vec& x);

// The same on caller memory: x has n samples, spectrum n/2 + 1 bins; they may not overlap.
// No allocation once the thread's scratch has grown to the length.
Status rfft(const double* x, int n, std::complex<double>* spectrum);
Status irfft(const std::complex<double>* spectrum, int n, double* x);

// The same straight on the caller's buffers, without copies, when they are SIMD-aligned as
// FFTW planned (scratch leases are; otherwise these copy like the above). rfft_direct keeps x.
// irfft_unscaled_direct overwrites `spectrum` and leaves x = n * irfft(spectrum): callers fold
// the 1/n into their own per-bin factors.
Status rfft_direct(const double* x, int n, std::complex<double>* spectrum);
Status irfft_unscaled_direct(std::complex<double>* spectrum, int n, double* x);

}  // namespace railcm
