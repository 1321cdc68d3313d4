// Number formatting for error messages: short, exact enough to recognise.
#pragma once

#include <algorithm>
#include <cstdio>
#include <string>
#include <string_view>

namespace railcm {

inline std::string fmt_num(double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", value);
  return buf;
}

// A user's text for a message: quoted, shortened to about 40 bytes, never cut inside a UTF-8
// character.
inline std::string quoted_excerpt(std::string_view s) {
  constexpr size_t kMax = 40;
  size_t cut = std::min(kMax, s.size());
  while (cut < s.size() && cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;
  std::string out(s.substr(0, cut));
  if (cut < s.size()) out += "...";
  return "'" + out + "'";
}

}  // namespace railcm
