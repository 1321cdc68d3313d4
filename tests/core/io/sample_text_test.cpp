#include "core/io/sample_text.hpp"

#include <gtest/gtest.h>

namespace railcm {
namespace {

TEST(SampleText, JsonArrays) {
  Vec x;
  ASSERT_TRUE(parse_json_array(" [1, 2.5 ,-3e-2] ", x).ok());
  ASSERT_EQ(x.size(), 3);
  EXPECT_EQ(x[2], -3e-2);
  ASSERT_TRUE(parse_json_array("[]", x).ok());
  EXPECT_EQ(x.size(), 0);
  EXPECT_FALSE(parse_json_array("[1,,2]", x).ok());
  EXPECT_NE(parse_json_array("[1, nan]", x).message().find("element 1"), std::string::npos);
  EXPECT_FALSE(parse_json_array("1, 2", x).ok());
  x.resize(2);
  x << 0.1f, -2.0;
  EXPECT_EQ(format_json_array(x), "[0.100000001,-2]");
}

}  // namespace
}  // namespace railcm
