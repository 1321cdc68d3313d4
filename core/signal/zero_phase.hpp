// Zero-phase Butterworth filters with validated parameters: each equals
// scipy.signal.sosfiltfilt(scipy.signal.butter(order, ..., fs=fs, output='sos'), x).
// Frequencies in Hz. Checks: fs > 0 and finite, order 1..12, 0 < f < fs/2, f_low < f_high,
// and the signal longer than SciPy's padding length. y may alias x.
#pragma once

#include "core/eigen_types.hpp"
#include "core/status.hpp"

namespace railcm {

Status lowpass(ConstVecRef x, double fs, double fc, int order, Vec& y);
Status highpass(ConstVecRef x, double fs, double fc, int order, Vec& y);
Status bandpass(ConstVecRef x, double fs, double f_low, double f_high, int order, Vec& y);
// bandpass of an x whose first `rest` samples are zero, without filtering over them: y gets
// x.size() - rest samples, equal bit for bit to bandpass's from sample `rest` on
// (sosfiltfilt_after_rest).
Status bandpass_after_rest(ConstVecRef x, double fs, double f_low, double f_high, int order, Eigen::Index rest,
                           Vec& y);

}  // namespace railcm
