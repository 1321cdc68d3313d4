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

Status too_many_samples() {
  return Status::TooLarge("holds more than " + std::to_string(kMaxRecordingSamples) +
                          " samples, the maximum recording length");
}

}  // namespace

Status parse_json_array(std::string_view text, Vec& samples) {
  std::string_view s = trim(text);
  if (s.size() < 2 || s.front() != '[' || s.back() != ']') {
    return Status::Error("text must be a JSON array of numbers such as [0.1, -2.5], found " + quoted_excerpt(s));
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
          return Status::Error("element " + std::to_string(values.size()) + " of the JSON array is too large for a double: " + quoted_excerpt(item));
        }
        if (n.outcome != JsonNumber::Outcome::kNumber || n.length != item.size()) {
          return Status::Error("element " + std::to_string(values.size()) + " of the JSON array is not a finite number: " + quoted_excerpt(item));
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

}  // namespace railcm
