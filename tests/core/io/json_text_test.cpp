// json_quoted: what JSON readers read back.
#include <gtest/gtest.h>

#include <string>

#include "core/io/json_text.hpp"

namespace railcm {
namespace {

TEST(JsonQuoted, EscapesQuotesBackslashesAndControlCharacters) {
  EXPECT_EQ(json_quoted("a\"b\\c"), "\"a\\\"b\\\\c\"");
  EXPECT_EQ(json_quoted(std::string("x\ny\x01", 4)), "\"x\\u000ay\\u0001\"");
  EXPECT_EQ(json_quoted(""), "\"\"");
}

TEST(JsonQuoted, KeepsUtf8OrEscapesBytesThatNeedNotBeUtf8) {
  const std::string text = "Vätteryd";  // ä is 0xC3 0xA4 in UTF-8
  EXPECT_EQ(json_quoted(text), "\"Vätteryd\"");
  EXPECT_EQ(json_quoted(text, NonAscii::kEscape), "\"V\\u00c3\\u00a4tteryd\"");
  EXPECT_EQ(json_quoted("\x7f", NonAscii::kEscape), "\"\\u007f\"");
}

}  // namespace
}  // namespace railcm
