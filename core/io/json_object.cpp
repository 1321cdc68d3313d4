#include "core/io/json_object.hpp"

#include <set>

#include "core/io/json_number.hpp"
#include "core/io/utf8.hpp"

namespace railcm {
namespace {

class Parser {
 public:
  explicit Parser(std::string_view text) : s_(text) {}

  Status parse(std::vector<JsonMember>& members) {
    members.clear();
    skip();
    if (!eat('{')) return fail("a JSON object must start with '{'");
    skip();
    if (eat('}')) return end();
    std::set<std::string> seen;
    while (true) {
      skip();
      std::string key;
      RAILCM_RETURN_IF_ERROR(string(key));
      if (!seen.insert(key).second) return fail("key \"" + key + "\" is given twice");
      skip();
      if (!eat(':')) return fail("expected ':' after key \"" + key + "\"");
      skip();
      JsonScalar value;
      RAILCM_RETURN_IF_ERROR(scalar(key, value));
      members.push_back({key, std::move(value)});
      skip();
      if (eat(',')) continue;
      if (eat('}')) return end();
      return fail("expected ',' or '}' after the value of \"" + key + "\"");
    }
  }

 private:
  Status end() {
    skip();
    return i_ == s_.size() ? Status::Ok() : fail("unexpected text after the object");
  }
  Status fail(const std::string& what) const {
    return Status::Error("invalid JSON at character " + std::to_string(i_ + 1) + ": " + what);
  }
  static bool blank(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }  // JSON's whitespace
  void skip() {
    while (i_ < s_.size() && blank(s_[i_])) ++i_;
  }
  bool eat(char c) {
    if (i_ < s_.size() && s_[i_] == c) return ++i_, true;
    return false;
  }
  bool word(std::string_view w) {
    if (s_.substr(i_, w.size()) == w) return i_ += w.size(), true;
    return false;
  }
  // A string: UTF-8 (RFC 8259's only encoding), escapes \" \\ \/ \b \f \n \r \t and \uXXXX (a
  // surrogate pair for a code point above U+FFFF, as Python's json.dumps writes non-ASCII).
  Status string(std::string& out) {
    if (!eat('"')) return fail("expected a string in double quotes");
    while (i_ < s_.size() && s_[i_] != '"') {
      const unsigned char c = static_cast<unsigned char>(s_[i_]);
      if (c < 0x20) return fail("control character in a string");
      if (c != '\\') {
        const size_t n = utf8_sequence_length(s_, i_);
        if (n == 0) return fail("a string's bytes are not valid UTF-8");
        out.append(s_.substr(i_, n));
        i_ += n;
        continue;
      }
      if (++i_ >= s_.size()) break;
      const char e = s_[i_++];
      switch (e) {
        case '"': case '\\': case '/': out += e; break;
        case 'n': out += '\n'; break;
        case 't': out += '\t'; break;
        case 'r': out += '\r'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'u': {
          char32_t unit = 0;
          RAILCM_RETURN_IF_ERROR(hex4(unit));
          if (unit >= 0xDC00 && unit <= 0xDFFF) return fail("\\u escape of a lone low surrogate");
          if (unit >= 0xD800 && unit <= 0xDBFF) {
            char32_t low = 0;
            if (!word("\\u")) return fail("\\u escape of a high surrogate not followed by a low one");
            RAILCM_RETURN_IF_ERROR(hex4(low));
            if (low < 0xDC00 || low > 0xDFFF) return fail("\\u escape of a high surrogate not followed by a low one");
            unit = 0x10000 + ((unit - 0xD800) << 10) + (low - 0xDC00);
          }
          append_utf8(out, unit);
          break;
        }
        default: return fail(std::string("unknown escape \\") + e);
      }
    }
    if (!eat('"')) return fail("unterminated string");
    return Status::Ok();
  }
  // The four hexadecimal digits of a \u escape.
  Status hex4(char32_t& unit) {
    unit = 0;
    for (int k = 0; k < 4; ++k, ++i_) {
      const char h = i_ < s_.size() ? s_[i_] : '\0';
      const int digit = h >= '0' && h <= '9' ? h - '0' : h >= 'a' && h <= 'f' ? h - 'a' + 10 : h >= 'A' && h <= 'F' ? h - 'A' + 10 : -1;
      if (digit < 0) return fail("\\u escape needs four hexadecimal digits");
      unit = unit * 16 + static_cast<char32_t>(digit);
    }
    return Status::Ok();
  }
  Status scalar(const std::string& key, JsonScalar& value) {
    if (i_ >= s_.size()) return fail("missing value for \"" + key + "\"");
    const char c = s_[i_];
    if (c == '"') {
      std::string text;
      RAILCM_RETURN_IF_ERROR(string(text));
      value = std::move(text);
      return Status::Ok();
    }
    if (c == '{' || c == '[') return fail("the value of \"" + key + "\" must be a number or a string, not an object or array");
    if (word("true")) return value = true, Status::Ok();
    if (word("false")) return value = false, Status::Ok();
    if (word("null")) return value = JsonNull{}, Status::Ok();
    return number(key, value);
  }

  // A number as JSON writes it (json_number.hpp), ending where the value does.
  Status number(const std::string& key, JsonScalar& value) {
    const JsonNumber n = read_json_number(s_.substr(i_));
    if (n.outcome == JsonNumber::Outcome::kTooLarge) {
      return fail("the value of \"" + key + "\" is too large for a double (beyond 1.8e308 in magnitude)");
    }
    const size_t end = i_ + n.length;
    const bool ends = end == s_.size() || s_[end] == ',' || s_[end] == '}' || blank(s_[end]);
    if (n.outcome != JsonNumber::Outcome::kNumber || !ends) {
      size_t stop = i_;
      while (stop < s_.size() && stop - i_ < 24 && s_[stop] != ',' && s_[stop] != '}' && !blank(s_[stop])) ++stop;
      return fail("the value of \"" + key + "\" is not a number, a string, true, false or null: found '" +
                  std::string(s_.substr(i_, stop - i_)) + "'");
    }
    i_ = end;
    value = n.value;
    return Status::Ok();
  }

  std::string_view s_;
  size_t i_ = 0;
};

}  // namespace

Status parse_flat_json_object(std::string_view text, std::vector<JsonMember>& members) {
  return Parser(text).parse(members);
}

}  // namespace railcm
