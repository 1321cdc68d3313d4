// A number as JSON writes it (RFC 8259): -?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)?. No
// leading zeros, '+' sign, bare '.', hexadecimal, Infinity or NaN, which other JSON readers
// (Python's json, JavaScript's JSON.parse) refuse too. A number too small for a double reads
// as zero with its sign, as those readers read it; one too large is refused.
#pragma once

#include <cstddef>
#include <string_view>

namespace railcm {

struct JsonNumber {
  enum class Outcome { kNumber, kNotANumber, kTooLarge };
  Outcome outcome = Outcome::kNotANumber;
  double value = 0;
  size_t length = 0;  // characters read from the start of the text (kNumber only)
};

// Reads the number at the start of text; what follows it is the caller's to check.
JsonNumber read_json_number(std::string_view text);

}  // namespace railcm
