// A flat JSON object, {"key": number | "text" | true | false | null, ...}: what simulation
// parameters and options look like. Nested objects and arrays are refused with the key named.
// It reads what RFC 8259 writes: numbers as json_number.hpp reads them, strings in UTF-8 with
// every JSON escape (\uXXXX and surrogate pairs too), kept as UTF-8.
#pragma once

#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "core/status.hpp"

namespace railcm {

struct JsonNull {};
using JsonScalar = std::variant<JsonNull, bool, double, std::string>;

struct JsonMember {
  std::string key;
  JsonScalar value;
};

// Members in the order written. Errors name the position and what was found; a key given twice
// is an error (which one would count is not obvious).
Status parse_flat_json_object(std::string_view text, std::vector<JsonMember>& members);

}  // namespace railcm
