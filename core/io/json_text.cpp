#include "core/io/json_text.hpp"

#include <cstdio>

namespace railcm {

std::string json_quoted(std::string_view text, NonAscii non_ascii) {
  std::string out = "\"";
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20 || (c >= 0x7f && non_ascii == NonAscii::kEscape)) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

}  // namespace railcm
