// Parsing signals from JSON text (delimited text: core/io/delimited_text.hpp).
// Locale-independent (std::from_chars); every error names the line/position and the text found.
#pragma once

#include <string>
#include <string_view>

#include "core/eigen_types.hpp"
#include "core/status.hpp"

namespace railcm {

// "[1, 2.5, -3e-2]" -> samples. Only a flat array of finite numbers is accepted.
Status parse_json_array(std::string_view text, Vec& samples);

// Writes samples as a JSON array with 9 significant digits (exact for float32 values).
std::string format_json_array(const Vec& samples);

}  // namespace railcm
