// ts_from_csv's JSON options (docs/functions.md, ts_from_csv): their table, and the reader's
// options from it.
#pragma once

#include <span>
#include <string_view>

#include "core/io/delimited_text.hpp"
#include "core/io/options.hpp"

namespace railcm {

std::span<const OptionSpec> delimited_text_option_specs();

Status parse_delimited_text_options(std::string_view json, DelimitedTextOptions& options);

}  // namespace railcm
