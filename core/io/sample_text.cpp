#include "core/io/sample_text.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/format.hpp"
#include "core/io/json_number.hpp"
#include "core/recording_limits.hpp"

namespace railcm {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// A whole field as one finite number; a leading '+' is allowed as in most CSV writers.
bool parse_number(std::string_view field, double& value) {
  field = trim(field);
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  if (field.empty()) return false;
  const char* end = field.data() + field.size();
  auto [ptr, ec] = std::from_chars(field.data(), end, value);
  return ec == std::errc() && ptr == end && std::isfinite(value);
}

// The text for a message, shortened to about 40 bytes, never inside a UTF-8 character.
std::string quoted(std::string_view s) {
  constexpr size_t kMax = 40;
  size_t cut = std::min(kMax, s.size());
  while (cut < s.size() && cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;
  std::string out(s.substr(0, cut));
  if (cut < s.size()) out += "...";
  return "'" + out + "'";
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t start = 0;
  for (size_t i = 0; i <= line.size(); ++i) {
    if (i == line.size() || line[i] == ',' || line[i] == ';' || line[i] == '\t') {
      fields.push_back(line.substr(start, i - start));
      start = i + 1;
    }
  }
  return fields;
}

Status too_many_samples() {
  return Status::TooLarge("holds more than " + std::to_string(kMaxRecordingSamples) +
                          " samples, the maximum recording length");
}

}  // namespace

Status parse_json_array(std::string_view text, Vec& samples) {
  std::string_view s = trim(text);
  if (s.size() < 2 || s.front() != '[' || s.back() != ']') {
    return Status::Error("text must be a JSON array of numbers such as [0.1, -2.5], found " + quoted(s));
  }
  s = trim(s.substr(1, s.size() - 2));
  std::vector<double> values;
  if (!s.empty()) {
    size_t start = 0;
    for (size_t i = 0; i <= s.size(); ++i) {
      if (i == s.size() || s[i] == ',') {
        const std::string_view item = trim(s.substr(start, i - start));
        const JsonNumber n = read_json_number(item);
        if (n.outcome == JsonNumber::Outcome::kTooLarge) {
          return Status::Error("element " + std::to_string(values.size()) + " of the JSON array is too large for a double: " + quoted(item));
        }
        if (n.outcome != JsonNumber::Outcome::kNumber || n.length != item.size()) {
          return Status::Error("element " + std::to_string(values.size()) + " of the JSON array is not a finite number: " + quoted(item));
        }
        if (values.size() == static_cast<size_t>(kMaxRecordingSamples)) return too_many_samples();
        values.push_back(n.value);
        start = i + 1;
      }
    }
  }
  samples = Eigen::Map<const Vec>(values.data(), static_cast<Eigen::Index>(values.size()));
  return Status::Ok();
}

std::string format_json_array(const Vec& samples) {
  std::string out = "[";
  char buf[32];
  for (Eigen::Index i = 0; i < samples.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%.9g", samples[i]);
    if (i) out += ",";
    out += buf;
  }
  out += "]";
  return out;
}

Status parse_csv_column(std::string_view text, int column, Vec& samples) {
  if (column < 0) return Status::Error("column = " + std::to_string(column) + " must be >= 1 (or 0 for the last column)");
  std::vector<double> values;
  size_t line_start = 0;
  int line_number = 0;
  int n_fields_expected = -1;
  bool first_line = true;
  while (line_start <= text.size()) {
    size_t line_end = text.find('\n', line_start);
    if (line_end == std::string_view::npos) line_end = text.size();
    const std::string_view line = trim(text.substr(line_start, line_end - line_start));
    ++line_number;
    line_start = line_end + 1;
    if (line.empty()) {
      if (line_end == text.size()) break;
      continue;
    }
    const auto fields = split_fields(line);
    const int n_fields = static_cast<int>(fields.size());
    const int index = column == 0 ? n_fields - 1 : column - 1;
    if (index >= n_fields) {
      return Status::Error("line " + std::to_string(line_number) + " has " + std::to_string(n_fields) +
                           " fields, fewer than column " + std::to_string(column));
    }
    double value;
    const bool numeric = parse_number(fields[index], value);
    if (first_line && !numeric) {  // a header
      first_line = false;
      continue;
    }
    first_line = false;
    if (!numeric) {
      return Status::Error("line " + std::to_string(line_number) + ", column " + std::to_string(index + 1) +
                           ": " + quoted(trim(fields[index])) + " is not a finite number");
    }
    if (n_fields_expected < 0) n_fields_expected = n_fields;
    if (n_fields != n_fields_expected) {
      return Status::Error("line " + std::to_string(line_number) + " has " + std::to_string(n_fields) +
                           " fields where earlier lines have " + std::to_string(n_fields_expected));
    }
    if (values.size() == static_cast<size_t>(kMaxRecordingSamples)) return too_many_samples();
    values.push_back(value);
    if (line_end == text.size()) break;
  }
  samples = Eigen::Map<const Vec>(values.data(), static_cast<Eigen::Index>(values.size()));
  return Status::Ok();
}

}  // namespace railcm
