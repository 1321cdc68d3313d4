// Text written as a JSON string literal (RFC 8259): quote, backslash and control characters
// escaped. Bytes of 0x7f and above are kept (the text is UTF-8), or, for text that need not be
// UTF-8 (a name read from a damaged file), written as \u00XX so that the JSON stays valid.
#pragma once

#include <string>
#include <string_view>

namespace railcm {

enum class NonAscii { kKeep, kEscape };

std::string json_quoted(std::string_view text, NonAscii non_ascii = NonAscii::kKeep);

}  // namespace railcm
