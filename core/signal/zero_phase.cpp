#include "core/signal/zero_phase.hpp"

#include "core/signal/butterworth.hpp"
#include "core/signal/filter_checks.hpp"
#include "core/signal/sosfiltfilt.hpp"

namespace railcm {

Status lowpass(ConstVecRef x, double fs, double fc, int order, Vec& y) {
  RAILCM_RETURN_IF_ERROR(check_sampling_rate(fs));
  RAILCM_RETURN_IF_ERROR(check_filter_order(order));
  RAILCM_RETURN_IF_ERROR(check_cutoff("fc", fc, fs));
  SosMatrix sos;
  RAILCM_RETURN_IF_ERROR(butter_sos(order, BandType::Lowpass, fc, 0.0, fs, sos));
  return sosfiltfilt(sos, x, y);
}

Status highpass(ConstVecRef x, double fs, double fc, int order, Vec& y) {
  RAILCM_RETURN_IF_ERROR(check_sampling_rate(fs));
  RAILCM_RETURN_IF_ERROR(check_filter_order(order));
  RAILCM_RETURN_IF_ERROR(check_cutoff("fc", fc, fs));
  SosMatrix sos;
  RAILCM_RETURN_IF_ERROR(butter_sos(order, BandType::Highpass, fc, 0.0, fs, sos));
  return sosfiltfilt(sos, x, y);
}

Status bandpass(ConstVecRef x, double fs, double f_low, double f_high, int order, Vec& y) {
  return bandpass_after_rest(x, fs, f_low, f_high, order, 0, y);  // nothing at rest: the whole filter
}

Status bandpass_after_rest(ConstVecRef x, double fs, double f_low, double f_high, int order, Eigen::Index rest,
                           Vec& y) {
  RAILCM_RETURN_IF_ERROR(check_sampling_rate(fs));
  RAILCM_RETURN_IF_ERROR(check_filter_order(order));
  RAILCM_RETURN_IF_ERROR(check_band("f_low", f_low, "f_high", f_high, fs));
  SosMatrix sos;
  RAILCM_RETURN_IF_ERROR(butter_sos(order, BandType::Bandpass, f_low, f_high, fs, sos));
  return sosfiltfilt_after_rest(sos, x, rest, y);
}

}  // namespace railcm
