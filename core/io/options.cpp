#include "core/io/options.hpp"

#include <cmath>
#include <stdexcept>

#include "core/format.hpp"
#include "core/io/json_object.hpp"

namespace railcm {
namespace {

// Strings here are appended, not built as "literal" + std::string(...): GCC 12's -Wrestrict
// misfires on that form.
std::string quoted(std::string_view s) { return std::string("\"").append(s).append("\""); }

// "one of "." or ","" / "one of "auto", "true" or "false"".
std::string choice_list(const std::vector<std::string_view>& choices) {
  std::string out;
  for (size_t i = 0; i < choices.size(); ++i) {
    if (i) out += i + 1 == choices.size() ? " or " : ", ";
    out += quoted(choices[i]);
  }
  return out;
}

std::string found(const JsonScalar& value) {
  if (std::holds_alternative<bool>(value)) return std::get<bool>(value) ? "true" : "false";
  if (std::holds_alternative<double>(value)) return fmt_num(std::get<double>(value));
  if (std::holds_alternative<std::string>(value)) return quoted(std::get<std::string>(value));
  return "null";
}

std::string range_text(const OptionSpec& spec) {
  const std::string unit = spec.unit.empty() ? "" : std::string(" ").append(spec.unit);
  const bool has_min = std::isfinite(spec.min), has_max = std::isfinite(spec.max);
  if (has_min && has_max) return " from " + fmt_num(spec.min) + " to " + fmt_num(spec.max) + unit;
  if (has_min) return " >= " + fmt_num(spec.min) + unit;
  if (has_max) return " <= " + fmt_num(spec.max) + unit;
  return unit.empty() ? "" : " in" + unit;
}

Status mismatch(const OptionSpec& spec, const std::string& must, const JsonScalar& value) {
  return Status::Error("options: " + quoted(spec.name) + " must be " + must + ", found " + found(value));
}

Status convert(const OptionSpec& spec, const JsonScalar& value, OptionValue& out) {
  switch (spec.type) {
    case OptionType::kNumber:
    case OptionType::kInteger: {
      const bool integer = spec.type == OptionType::kInteger;
      const std::string must = (integer ? "an integer" : "a number") + range_text(spec);
      if (!std::holds_alternative<double>(value)) return mismatch(spec, must, value);
      const double x = std::get<double>(value);
      if (!std::isfinite(x) || (integer && x != std::floor(x)) || x < spec.min || x > spec.max) {
        return mismatch(spec, must, value);
      }
      out = x;
      return Status::Ok();
    }
    case OptionType::kBool:
      if (!std::holds_alternative<bool>(value)) return mismatch(spec, "true or false", value);
      out = std::get<bool>(value);
      return Status::Ok();
    case OptionType::kText:
      if (!std::holds_alternative<std::string>(value)) return mismatch(spec, "a string", value);
      out = std::get<std::string>(value);
      return Status::Ok();
    case OptionType::kChoice: {
      std::string text;
      if (std::holds_alternative<std::string>(value)) {
        text = std::get<std::string>(value);
      } else if (std::holds_alternative<bool>(value)) {
        text = std::get<bool>(value) ? "true" : "false";
      }
      for (std::string_view choice : spec.choices) {
        if (!text.empty() && choice == text) {
          out = text;
          return Status::Ok();
        }
      }
      return mismatch(spec, "one of " + choice_list(spec.choices), value);
    }
  }
  return Status::Error("options: " + quoted(spec.name) + " has an unknown type");
}

}  // namespace

const Options::Entry& Options::entry(std::string_view name) const {
  for (const Entry& e : entries_) {
    if (e.name == name) return e;
  }
  throw std::logic_error("no option named " + std::string(name));
}

bool Options::given(std::string_view name) const { return entry(name).given; }

bool Options::has_value(std::string_view name) const {
  return !std::holds_alternative<NoValue>(entry(name).value);
}

double Options::number(std::string_view name) const { return std::get<double>(entry(name).value); }

long long Options::integer(std::string_view name) const {
  return static_cast<long long>(std::get<double>(entry(name).value));
}

bool Options::boolean(std::string_view name) const { return std::get<bool>(entry(name).value); }

const std::string& Options::text(std::string_view name) const { return std::get<std::string>(entry(name).value); }

Status parse_options(std::string_view json, std::span<const OptionSpec> specs, Options& out) {
  std::vector<JsonMember> members;
  const Status parsed = parse_flat_json_object(json, members);
  if (!parsed.ok()) return Status::Error("options: " + parsed.message());
  out.entries_.clear();
  for (const OptionSpec& spec : specs) out.entries_.push_back({spec.name, spec.default_value, false});
  for (const JsonMember& member : members) {
    size_t k = 0;
    while (k < specs.size() && specs[k].name != member.key) ++k;
    if (k == specs.size()) {
      std::string known;
      for (const OptionSpec& spec : specs) known += (known.empty() ? "" : ", ") + quoted(spec.name);
      return Status::Error("options: unknown key " + quoted(member.key) + " (known: " + known + ")");
    }
    if (std::holds_alternative<JsonNull>(member.value)) continue;  // as if left out
    RAILCM_RETURN_IF_ERROR(convert(specs[k], member.value, out.entries_[k].value));
    out.entries_[k].given = true;
  }
  return Status::Ok();
}

}  // namespace railcm
