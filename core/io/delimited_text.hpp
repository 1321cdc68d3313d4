// Delimited text recordings (CSV and what loggers export as such): one column of samples, read
// so that a file is never misread. The delimiter (',', ';', tab or blanks), the decimal
// separator ('.' or ','), a header line, units and a time column are detected or given; a file
// that reads two ways is refused naming the line and both readings (docs/functions.md,
// ts_from_csv). A sample is the float32 nearest to its decimal text.
#pragma once

#include <string>
#include <string_view>

#include "core/eigen_types.hpp"
#include "core/status.hpp"

namespace railcm {

enum class HeaderMode { kAuto, kPresent, kAbsent };
enum class AccelUnits { kUnstated, kMetresPerSecondSquared, kStandardGravity };
enum class TimeUnit { kUnstated, kSecond, kMillisecond, kMicrosecond };

// m/s² per g: the standard acceleration of gravity (CGPM 1901), exact by definition.
inline constexpr double kStandardGravity = 9.80665;

struct DelimitedTextOptions {
  char delimiter = 0;  // 0: detected; ',', ';', '\t', or ' ' (any run of blanks)
  char decimal = 0;    // 0: detected; '.' or ','
  HeaderMode header = HeaderMode::kAuto;
  int column = 0;       // the samples' column, from 1; 0: the last
  int time_column = 0;  // from 1; 0: none
  // Columns by their header names instead ("accel", or "accel [g]" with its unit): they
  // require a header line. Empty: not by name.
  std::string column_name;
  std::string time_column_name;
  AccelUnits units = AccelUnits::kUnstated;  // unstated here and in the header: m/s²
  TimeUnit time_unit = TimeUnit::kUnstated;  // of the time column; unstated here and in the header: s
  double fs = 0;        // Hz; > 0: the rate the time column must give
};

struct DelimitedTextReading {
  Vec samples;          // m/s² (a file in g is converted), float32 values
  double fs = 0;        // Hz, derived from the time column; 0 without one
  char delimiter = 0;   // as read; 0 when every line is one field
  char decimal = '.';
  bool header = false;
};

Status read_delimited_text(std::string_view text, const DelimitedTextOptions& options, DelimitedTextReading& out);

// The float32 nearest to the decimal text (correctly rounded, not through a double), with
// `decimal` as the separator and an optional leading '+'. False unless the whole field is a
// finite number within the float32 range; a magnitude below the smallest subnormal gives ±0.
bool parse_float32(std::string_view field, char decimal, float& value);

}  // namespace railcm
