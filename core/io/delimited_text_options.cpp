#include "core/io/delimited_text_options.hpp"

#include <vector>

#include "core/recording_limits.hpp"

namespace railcm {

std::span<const OptionSpec> delimited_text_option_specs() {
  using T = OptionType;
  static const std::vector<OptionSpec> specs = {
      {.name = "delimiter", .type = T::kChoice, .description = "between fields; detected when left out",
       .choices = {",", ";", "\t", " "}},
      {.name = "decimal", .type = T::kChoice, .description = "the decimal separator; detected when left out",
       .choices = {".", ","}},
      {.name = "header", .type = T::kChoice, .default_value = std::string("auto"),
       .description = "whether the first line is a header", .choices = {"auto", "true", "false"}},
      {.name = "column", .type = T::kInteger, .default_value = 0.0,
       .description = "the samples' column from 1; 0: the last", .min = 0, .max = 1000000},
      {.name = "time_column", .type = T::kInteger, .description = "a column of times, from which the rate is derived",
       .min = 1, .max = 1000000},
      {.name = "column_name", .type = T::kText, .description = "the samples' column by its header name"},
      {.name = "time_column_name", .type = T::kText, .description = "the time column by its header name"},
      {.name = "time_unit", .type = T::kChoice, .description = "of the time column (else its header's, else s)",
       .choices = {"s", "ms", "us"}},
      {.name = "units", .type = T::kChoice, .description = "of the samples (else the header's, else m/s2)",
       .choices = {"m/s2", "g"}},
      {.name = "fs", .type = T::kNumber, .description = "the rate the time column must give",
       .min = kMinSampleRate, .max = kMaxSampleRate, .unit = "Hz"},
  };
  return specs;
}

Status parse_delimited_text_options(std::string_view json, DelimitedTextOptions& options) {
  Options o;
  RAILCM_RETURN_IF_ERROR(parse_options(json, delimited_text_option_specs(), o));
  if (o.has_value("delimiter")) options.delimiter = o.text("delimiter")[0];
  if (o.has_value("decimal")) options.decimal = o.text("decimal")[0];
  const std::string& header = o.text("header");
  options.header = header == "true" ? HeaderMode::kPresent : header == "false" ? HeaderMode::kAbsent : HeaderMode::kAuto;
  options.column = static_cast<int>(o.integer("column"));
  if (o.has_value("time_column")) options.time_column = static_cast<int>(o.integer("time_column"));
  if (o.has_value("column_name")) options.column_name = o.text("column_name");
  if (o.has_value("time_column_name")) options.time_column_name = o.text("time_column_name");
  if (o.has_value("time_unit")) {
    const std::string& u = o.text("time_unit");
    options.time_unit = u == "ms" ? TimeUnit::kMillisecond : u == "us" ? TimeUnit::kMicrosecond : TimeUnit::kSecond;
  }
  if (o.has_value("units")) {
    options.units = o.text("units") == "g" ? AccelUnits::kStandardGravity : AccelUnits::kMetresPerSecondSquared;
  }
  if (o.has_value("fs")) {
    if (!o.has_value("time_column") && !o.has_value("time_column_name")) {
      return Status::Error("options: \"fs\" is checked against a time column: give \"time_column\" too");
    }
    options.fs = o.number("fs");
  }
  if (options.delimiter == ',' && options.decimal == ',') {
    return Status::Error("options: \"delimiter\" and \"decimal\" cannot both be \",\"");
  }
  return Status::Ok();
}

}  // namespace railcm
