#include "core/io/json_object.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace railcm {
namespace {

TEST(JsonObject, ParsesFlatObjects) {
  std::vector<JsonMember> m;
  ASSERT_TRUE(parse_flat_json_object(R"( {"speed": 44.4, "design":"EV-60E", "x": -1e-3, "b": true, "n": null} )", m).ok());
  ASSERT_EQ(m.size(), 5u);
  EXPECT_EQ(m[0].key, "speed");
  EXPECT_EQ(std::get<double>(m[0].value), 44.4);
  EXPECT_EQ(std::get<std::string>(m[1].value), "EV-60E");
  EXPECT_EQ(std::get<double>(m[2].value), -1e-3);
  EXPECT_TRUE(std::get<bool>(m[3].value));
  EXPECT_TRUE(std::holds_alternative<JsonNull>(m[4].value));
  ASSERT_TRUE(parse_flat_json_object("{}", m).ok());
  EXPECT_TRUE(m.empty());
  ASSERT_TRUE(parse_flat_json_object(R"({"a\"b": "c\\d"})", m).ok());
  EXPECT_EQ(m[0].key, "a\"b");
  EXPECT_EQ(std::get<std::string>(m[0].value), "c\\d");
}

TEST(JsonObject, ErrorsSayWhereAndWhat) {
  std::vector<JsonMember> m;
  auto error = [&](const char* text) {
    const Status s = parse_flat_json_object(text, m);
    return s.ok() ? std::string("ok") : s.message();
  };
  EXPECT_NE(error("[1, 2]").find("must start with '{'"), std::string::npos);
  EXPECT_NE(error(R"({"a": {"b": 1}})").find("\"a\" must be a number or a string"), std::string::npos);
  EXPECT_NE(error(R"({"a": 1, "a": 2})").find("given twice"), std::string::npos);
  EXPECT_NE(error(R"({"a": 1)").find("expected ',' or '}'"), std::string::npos);
  EXPECT_NE(error(R"({"a": 1e999})").find("\"a\" is too large for a double"), std::string::npos);
  EXPECT_NE(error(R"({"a": 007})").find("\"a\" is not a number, a string, true, false or null: found '007'"),
            std::string::npos);
  EXPECT_NE(error(R"({"a": 1} x)").find("unexpected text"), std::string::npos);
  EXPECT_NE(error(R"({"a": "b)").find("unterminated"), std::string::npos);
  EXPECT_NE(error("").find("character 1"), std::string::npos);
}

TEST(JsonObject, StringsAreUtf8WithEveryJsonEscape) {
  std::vector<JsonMember> m;
  ASSERT_TRUE(parse_flat_json_object(R"({"k\u00e9": "\u0041\u00e9\u20ac\ud834\udd1e\/\b\f\n\r\t", "z": "\u0000"})", m).ok());
  EXPECT_EQ(m[0].key, "k\xc3\xa9");
  EXPECT_EQ(std::get<std::string>(m[0].value), "A\xc3\xa9\xe2\x82\xac\xf0\x9d\x84\x9e/\b\f\n\r\t");
  EXPECT_EQ(std::get<std::string>(m[1].value), std::string(1, '\0'));
  // Raw UTF-8 is kept as it is.
  ASSERT_TRUE(parse_flat_json_object("{\"a\": \"\xc3\xa9\xe2\x82\xac\xf0\x9d\x84\x9e\"}", m).ok());
  EXPECT_EQ(std::get<std::string>(m[0].value), "\xc3\xa9\xe2\x82\xac\xf0\x9d\x84\x9e");
  auto error = [&](const std::string& value) {
    const Status s = parse_flat_json_object("{\"a\": \"" + value + "\"}", m);
    return s.ok() ? std::string("ok") : s.message();
  };
  for (const char* lone : {"\\ud800", "\\udc00", "\\ud800\\u0041", "\\ud800x"}) {
    EXPECT_NE(error(lone).find("surrogate"), std::string::npos) << lone;
  }
  for (const char* short_hex : {"\\u12", "\\uZZZZ", "\\u00g0"}) {
    EXPECT_NE(error(short_hex).find("four hexadecimal digits"), std::string::npos) << short_hex;
  }
  EXPECT_NE(error("\\x41").find("unknown escape"), std::string::npos);
  // Bytes that are no UTF-8: a lone byte above 0x7f, an overlong NUL, a surrogate, a cut
  // sequence, a code point above U+10FFFF.
  for (const char* bytes : {"\xff", "\x80", "\xc0\x80", "\xed\xa0\x80", "\xe2\x82", "\xf4\x90\x80\x80"}) {
    EXPECT_NE(error(bytes).find("not valid UTF-8"), std::string::npos) << error(bytes);
  }
}

// Numbers as RFC 8259 writes them, what Python's json and other readers accept
// (tests/ext/test_json_params.py compares the two on mutated texts).
TEST(JsonObject, ReadsNumbersAsJsonReadersDo) {
  std::vector<JsonMember> m;
  auto number = [&](const std::string& text, double& value) {
    const Status s = parse_flat_json_object("{\"a\": " + text + "}", m);
    if (s.ok()) value = std::get<double>(m[0].value);
    return s.ok();
  };
  double v = 0;
  for (const char* bad : {"007", "00", "01.5", "1.", ".5", "-.5", "+1", "-", "1e", "1e+", "0x10", "1_000", "Infinity",
                          "NaN", "1.5.2", "1e5e5", "--1", "1e999", "-1e999"}) {
    EXPECT_FALSE(number(bad, v)) << bad << " read as " << v;
  }
  ASSERT_TRUE(number("-0", v));
  EXPECT_TRUE(v == 0 && std::signbit(v));
  ASSERT_TRUE(number("1E+5", v));
  EXPECT_EQ(v, 1e5);
  ASSERT_TRUE(number("2e-1", v));
  EXPECT_EQ(v, 0.2);
  ASSERT_TRUE(number("4.9e-324", v));  // the least subnormal
  EXPECT_EQ(v, 4.9e-324);
  // Too small for a double: zero, keeping the sign, as Python's json reads it.
  for (const char* tiny : {"1e-400", "2e-324", "0.000000000000000000000000000000000000000000000000000001e-300",
                           "123e-99999999999999999999"}) {
    ASSERT_TRUE(number(tiny, v)) << tiny;
    EXPECT_EQ(v, 0.0) << tiny;
    EXPECT_FALSE(std::signbit(v)) << tiny;
  }
  ASSERT_TRUE(number("-1e-400", v));
  EXPECT_TRUE(v == 0 && std::signbit(v));
  // Large but in range; past it by digits alone, or by a huge exponent.
  ASSERT_TRUE(number("1.7976931348623157e308", v));
  EXPECT_EQ(v, 1.7976931348623157e308);
  EXPECT_FALSE(number("1" + std::string(400, '0'), v));
  EXPECT_FALSE(number("0.5e99999999999999999999", v));
  ASSERT_TRUE(number("0e99999999999999999999", v));
  EXPECT_EQ(v, 0.0);
}

}  // namespace
}  // namespace railcm
