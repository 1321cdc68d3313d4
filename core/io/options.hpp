// Typed options from a flat JSON object: one table of option specs (name, type, range, unit,
// choices, default, description) per function, so that every JSON options argument is read,
// checked and documented the same way. Unknown keys are refused, naming them; a JSON null is the
// same as leaving the key out (its default).
#pragma once

#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "core/status.hpp"

namespace railcm {

enum class OptionType {
  kNumber,   // a finite JSON number within [min, max]
  kInteger,  // a JSON number without fraction within [min, max]
  kBool,     // true or false
  kText,     // any JSON string
  kChoice,   // one of `choices`; true and false count as the texts "true" and "false"
};

// No value: the option was left out and has no default (a caller detects or derives it).
struct NoValue {};
using OptionValue = std::variant<NoValue, bool, double, std::string>;

struct OptionSpec {
  std::string_view name;
  OptionType type;
  OptionValue default_value = NoValue{};
  std::string_view description = {};
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  std::string_view unit = {};                // SI, written after numbers in messages ("Hz")
  std::vector<std::string_view> choices = {};  // kChoice only
};

// The values of one options object, by name; every spec's name is present (its default when the
// key was not given).
class Options {
 public:
  bool given(std::string_view name) const;       // in the JSON, not null
  bool has_value(std::string_view name) const;   // given, or a default
  double number(std::string_view name) const;    // kNumber, kInteger
  long long integer(std::string_view name) const;
  bool boolean(std::string_view name) const;
  const std::string& text(std::string_view name) const;  // kText, kChoice

 private:
  friend Status parse_options(std::string_view, std::span<const OptionSpec>, Options&);
  struct Entry {
    std::string_view name;
    OptionValue value;
    bool given;
  };
  const Entry& entry(std::string_view name) const;  // a name not in the specs is a programming error
  std::vector<Entry> entries_;
};

// Parses `json` (a flat JSON object) against `specs`. Errors start with "options: " and name the
// key, what it must be and what was found: options: "decimal" must be one of "." or ",", found ";"
Status parse_options(std::string_view json, std::span<const OptionSpec> specs, Options& out);

}  // namespace railcm
