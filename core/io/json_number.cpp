#include "core/io/json_number.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

namespace railcm {

JsonNumber read_json_number(std::string_view s) {
  JsonNumber out;
  size_t j = 0;
  auto digits = [&] {
    const size_t first = j;
    while (j < s.size() && s[j] >= '0' && s[j] <= '9') ++j;
    return s.substr(first, j - first);
  };
  const bool negative = j < s.size() && s[j] == '-';
  if (negative) ++j;
  const std::string_view whole = digits();
  if (whole.empty() || (whole.size() > 1 && whole[0] == '0')) return out;
  std::string_view fraction;
  if (j < s.size() && s[j] == '.') {
    ++j;
    fraction = digits();
    if (fraction.empty()) return out;
  }
  long long exponent = 0;  // saturated: only its sign and size beyond 10^9 matter
  if (j < s.size() && (s[j] == 'e' || s[j] == 'E')) {
    ++j;
    const bool minus = j < s.size() && s[j] == '-';
    if (j < s.size() && (s[j] == '-' || s[j] == '+')) ++j;
    const std::string_view e = digits();
    if (e.empty()) return out;
    for (const char c : e) exponent = std::min<long long>(exponent * 10 + (c - '0'), 1'000'000'000);
    if (minus) exponent = -exponent;
  }
  double value = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + j, value);
  if (ec == std::errc::result_out_of_range) {
    // Out of range one way or the other; below 1 in magnitude it can only be an underflow.
    // The power of ten of the first non-zero digit, before the exponent:
    const size_t lead = fraction.find_first_not_of('0');
    const long long power = whole != "0" ? static_cast<long long>(whole.size()) - 1
                                         : -static_cast<long long>(lead == std::string_view::npos ? 0 : lead + 1);
    if (power + exponent >= 0) {
      out.outcome = JsonNumber::Outcome::kTooLarge;
      return out;
    }
    value = negative ? -0.0 : 0.0;
  } else if (ec != std::errc() || ptr != s.data() + j || !std::isfinite(value)) {
    return out;
  }
  out.outcome = JsonNumber::Outcome::kNumber;
  out.value = value;
  out.length = j;
  return out;
}

}  // namespace railcm
