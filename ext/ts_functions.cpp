// ts_*: signal codecs, basic measures and zero-phase filters. See docs/functions.md.
#include <cmath>
#include <cstring>

#include "core/format.hpp"
#include "core/io/recording_codec.hpp"
#include "core/io/delimited_text.hpp"
#include "core/io/delimited_text_options.hpp"
#include "core/io/sample_text.hpp"
#include "core/signal/integrate.hpp"
#include "core/signal/zero_phase.hpp"
#include "core/recording_limits.hpp"
#include "ext/functions.hpp"
#include "ext/table_function.hpp"

namespace railcm::ext {
namespace {

constexpr int kDefaultOrder = 4;

int order_arg(const Call& call, int i) {
  if (!call.has(i)) return kDefaultOrder;
  const long long order = call.integer(i, "order");
  if (order < 1 || order > 12) call.fail_arg(i, "order", "must be between 1 and 12, found " + std::to_string(order));
  return static_cast<int>(order);
}

void ts_from_json(Call& call) {
  Vec samples;
  call.check(parse_json_array(call.text(0, "json"), samples));
  call.result_signal(samples);
}

void ts_to_json(Call& call) { call.result_text(format_json_array(call.signal(0, "signal"))); }

// The second argument: a column number (INTEGER, as before options existed) or JSON options.
DelimitedTextOptions csv_options(const Call& call, int i) {
  DelimitedTextOptions options;
  if (!call.has(i)) return options;
  const int type = sqlite3_value_type(call.value(i));
  if (type == SQLITE_TEXT) {
    const Status parsed = parse_delimited_text_options(call.text(i, "options"), options);
    if (!parsed.ok()) call.fail_arg(i, "column or options", "TEXT: " + parsed.message());
    return options;
  }
  if (type == SQLITE_BLOB) {
    call.fail_arg(i, "column or options", "must be a column number or TEXT of JSON options, found BLOB");
  }
  const long long c = call.integer(i, "column");
  if (c < 1 || c > 1000000) call.fail_arg(i, "column", "must be >= 1, found " + std::to_string(c));
  options.column = static_cast<int>(c);
  return options;
}

void ts_from_csv(Call& call) {
  DelimitedTextReading reading;
  call.check(read_delimited_text(call.text(0, "csv"), csv_options(call, 1), reading));
  call.result_signal(reading.samples);
}

void ts_csv_rate(Call& call) {
  const DelimitedTextOptions options = csv_options(call, 1);
  if (!options.time_column && options.time_column_name.empty()) {
    call.fail_arg(1, "options", "must give \"time_column\" or \"time_column_name\": the rate comes from a time column");
  }
  DelimitedTextReading reading;
  call.check(read_delimited_text(call.text(0, "csv"), options, reading));
  call.result_double(reading.fs);
}

void ts_from_int16(Call& call) {
  const std::string_view bytes = call.blob(0, "blob");
  const double scale = call.real(1, "scale");
  if (bytes.size() % 2 != 0) {
    call.fail_arg(0, "blob", "invalid int16 BLOB length: must be divisible by 2, found " + std::to_string(bytes.size()));
  }
  if (bytes.size() / 2 > static_cast<size_t>(kMaxRecordingSamples)) {
    call.fail_arg(0, "blob", over_recording_limit(static_cast<long long>(bytes.size() / 2)), SQLITE_TOOBIG);
  }
  Vec samples(static_cast<Eigen::Index>(bytes.size() / 2));
  for (Eigen::Index i = 0; i < samples.size(); ++i) {
    const auto lo = static_cast<unsigned char>(bytes[2 * i]);
    const auto hi = static_cast<unsigned char>(bytes[2 * i + 1]);
    samples[i] = static_cast<int16_t>(static_cast<uint16_t>(lo | hi << 8)) * scale;
  }
  call.result_signal(samples);
}

// The recording in the codec's lossless form when its samples are a converter's steps and that is
// smaller, else as float32 (core/io/recording_codec.hpp); every function reads either.
void ts_encode(Call& call) {
  const Vec x = call.signal(0, "signal");
  std::vector<float> samples(static_cast<size_t>(x.size()));
  for (Eigen::Index i = 0; i < x.size(); ++i) samples[static_cast<size_t>(i)] = static_cast<float>(x[i]);
  const std::string bytes = encode_recording(samples);
  call.result_blob(bytes.data(), bytes.size());
}

void ts_len(Call& call) {
  const std::string_view bytes = call.blob(0, "signal");
  if (is_coded_recording(bytes.data(), bytes.size())) {  // checked whole, as every function reads it
    call.result_int(static_cast<long long>(call.signal(0, "signal").size()));
    return;
  }
  if (bytes.size() % 4 != 0) {
    call.fail_arg(0, "signal", "invalid float32 BLOB length: must be divisible by 4, found " + std::to_string(bytes.size()));
  }
  call.result_int(static_cast<long long>(bytes.size() / 4));
}

Vec nonempty_signal(const Call& call, int i) {
  Vec x = call.signal(i, "signal");
  if (x.size() == 0) call.fail_arg(i, "signal", "is empty (0 samples)");
  return x;
}

void ts_rms(Call& call) {
  const Vec x = nonempty_signal(call, 0);
  call.result_double(std::sqrt(x.squaredNorm() / static_cast<double>(x.size())));
}

void ts_max_abs(Call& call) { call.result_double(nonempty_signal(call, 0).cwiseAbs().maxCoeff()); }

void ts_slice(Call& call) {
  const Vec x = call.signal(0, "signal");
  const double fs = call.positive(1, "fs", "Hz");
  const double t0 = call.real(2, "t0");
  const double t1 = call.real(3, "t1");
  if (!(t1 > t0)) call.fail_arg(3, "t1", "= " + fmt_num(t1) + " s must be greater than t0 = " + fmt_num(t0) + " s");
  // Samples i with t0 <= i/fs < t1, clipped to the signal.
  const double n = static_cast<double>(x.size());
  const double first = std::clamp(std::ceil(t0 * fs - 1e-9), 0.0, n);
  const double last = std::clamp(std::ceil(t1 * fs - 1e-9), 0.0, n);
  const auto i0 = static_cast<Eigen::Index>(first);
  const auto i1 = static_cast<Eigen::Index>(std::max(first, last));
  call.result_signal(x.segment(i0, i1 - i0));
}

void ts_lowpass(Call& call) {
  Vec y;
  call.check(lowpass(call.signal(0, "signal"), call.positive(1, "fs", "Hz"), call.real(2, "fc"), order_arg(call, 3), y));
  call.result_signal(y);
}

void ts_highpass(Call& call) {
  Vec y;
  call.check(highpass(call.signal(0, "signal"), call.positive(1, "fs", "Hz"), call.real(2, "fc"), order_arg(call, 3), y));
  call.result_signal(y);
}

void ts_bandpass(Call& call) {
  Vec y;
  call.check(bandpass(call.signal(0, "signal"), call.positive(1, "fs", "Hz"), call.real(2, "f_low"),
                      call.real(3, "f_high"), order_arg(call, 4), y));
  call.result_signal(y);
}

void ts_bandpass_wavelength(Call& call) {
  const Vec x = call.signal(0, "signal");
  const double fs = call.positive(1, "fs", "Hz");
  const double speed = call.positive(2, "speed", "m/s");
  const double lambda_long = call.positive(3, "lambda_long", "m");
  const double lambda_short = call.positive(4, "lambda_short", "m");
  if (!(lambda_long > lambda_short)) {
    call.fail_arg(3, "lambda_long", "= " + fmt_num(lambda_long) + " m must be greater than lambda_short = " +
                                        fmt_num(lambda_short) + " m");
  }
  if (speed / lambda_short >= fs / 2) {
    call.fail_arg(4, "lambda_short", "= " + fmt_num(lambda_short) + " m puts speed/lambda_short = " +
                                         fmt_num(speed / lambda_short) + " Hz at or above the Nyquist frequency " +
                                         fmt_num(fs / 2) + " Hz (speed " + fmt_num(speed) + " m/s)");
  }
  Vec y;
  call.check(bandpass(x, fs, speed / lambda_long, speed / lambda_short, order_arg(call, 5), y));
  call.result_signal(y);
}

void ts_integrate(Call& call) {
  const Vec x = call.signal(0, "signal");
  const double fs = call.positive(1, "fs", "Hz");
  const double f_highpass = call.has(2) ? call.positive(2, "f_highpass", "Hz") : 0.5;
  const int times = call.has(3) ? static_cast<int>(call.integer(3, "times")) : 1;
  if (times != 1 && times != 2) call.fail_arg(3, "times", "must be 1 or 2, found " + std::to_string(times));
  Vec y;
  call.check(integrate_fd(x, fs, times, f_highpass, kDefaultOrder, y));
  call.result_signal(y);
}

void ts_each_rows(Call& call, TableResult& out) {
  const Vec x = call.signal(0, "signal");
  const bool timed = call.has(1);
  const double fs = timed ? call.positive(1, "fs", "Hz") : 0.0;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    out.add_row({static_cast<long long>(i), timed ? Cell(static_cast<double>(i) / fs) : Cell(), x[i]});
  }
}

}  // namespace

const std::vector<ScalarFunction>& ts_scalar_functions() {
  static const std::vector<ScalarFunction> table = {
      {"ts_from_json", guarded<ts_from_json>, 1, 1, kPure},
      {"ts_to_json", guarded<ts_to_json>, 1, 1, kPure},
      {"ts_from_csv", guarded<ts_from_csv>, 1, 2, kPure},
      {"ts_csv_rate", guarded<ts_csv_rate>, 2, 2, kPure},
      {"ts_from_int16", guarded<ts_from_int16>, 2, 2, kPure},
      {"ts_encode", guarded<ts_encode>, 1, 1, kPure},
      {"ts_len", guarded<ts_len>, 1, 1, kPure},
      {"ts_rms", guarded<ts_rms>, 1, 1, kPure},
      {"ts_max_abs", guarded<ts_max_abs>, 1, 1, kPure},
      {"ts_slice", guarded<ts_slice>, 4, 4, kPure},
      {"ts_lowpass", guarded<ts_lowpass>, 3, 4, kPure},
      {"ts_highpass", guarded<ts_highpass>, 3, 4, kPure},
      {"ts_bandpass", guarded<ts_bandpass>, 4, 5, kPure},
      {"ts_bandpass_wavelength", guarded<ts_bandpass_wavelength>, 5, 6, kPure},
      {"ts_integrate", guarded<ts_integrate>, 2, 4, kPure},
  };
  return table;
}

const std::vector<TableFunction>& ts_table_functions() {
  static const std::vector<TableFunction> table = {
      {"ts_each", "i INTEGER, t REAL, value REAL", {"signal", "fs"}, 1, ts_each_rows, kPure},
  };
  return table;
}

}  // namespace railcm::ext
