// UTF-8 as RFC 3629 defines it: well-formed sequences (no overlong forms, no surrogates, nothing
// above U+10FFFF), for texts that must be valid UTF-8 (JSON strings, SQL error messages).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace railcm {

// Bytes of the well-formed sequence that starts at bytes[i], or 0 where none does (and for
// NUL, which no caller wants raw).
size_t utf8_sequence_length(std::string_view bytes, size_t i);

// Appends code point cp (at most U+10FFFF, not a surrogate) as UTF-8.
void append_utf8(std::string& out, char32_t cp);

}  // namespace railcm
