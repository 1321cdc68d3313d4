#include "core/io/options.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace railcm {
namespace {

const std::vector<OptionSpec>& specs() {
  using T = OptionType;
  static const std::vector<OptionSpec> table = {
      {.name = "decimal", .type = T::kChoice, .default_value = std::string("."), .choices = {".", ","}},
      {.name = "header", .type = T::kChoice, .default_value = std::string("auto"), .choices = {"auto", "true", "false"}},
      {.name = "fs", .type = T::kNumber, .min = 100, .max = 100000, .unit = "Hz"},
      {.name = "column", .type = T::kInteger, .default_value = 0.0, .min = 0, .max = 1000},
      {.name = "strict", .type = T::kBool, .default_value = false},
      {.name = "label", .type = T::kText},
  };
  return table;
}

Status parse(std::string_view json, Options& o) { return parse_options(json, specs(), o); }

TEST(Options, DefaultsAndTypedValues) {
  Options o;
  ASSERT_TRUE(parse("{}", o).ok());
  EXPECT_EQ(o.text("decimal"), ".");
  EXPECT_FALSE(o.given("decimal"));
  EXPECT_FALSE(o.has_value("fs"));
  EXPECT_EQ(o.integer("column"), 0);
  EXPECT_FALSE(o.boolean("strict"));
  const Status s = parse(R"({"decimal": ",", "header": false, "fs": 2000, "column": 3, "strict": true, "label": "é"})", o);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(o.text("decimal"), ",");
  EXPECT_TRUE(o.given("decimal"));
  EXPECT_EQ(o.text("header"), "false");  // a JSON false is the choice "false"
  EXPECT_EQ(o.number("fs"), 2000);
  EXPECT_EQ(o.integer("column"), 3);
  EXPECT_TRUE(o.boolean("strict"));
  EXPECT_EQ(o.text("label"), "é");
  ASSERT_TRUE(parse(R"({"fs": null})", o).ok());  // null: as if left out
  EXPECT_FALSE(o.has_value("fs"));
}

TEST(Options, ErrorsNameTheKeyWhatItMustBeAndTheValue) {
  Options o;
  EXPECT_EQ(parse(R"({"decimal": ";"})", o).message(), R"(options: "decimal" must be one of "." or ",", found ";")");
  EXPECT_EQ(parse(R"({"header": 1})", o).message(),
            R"(options: "header" must be one of "auto", "true" or "false", found 1)");
  EXPECT_EQ(parse(R"({"fs": 50})", o).message(), R"(options: "fs" must be a number from 100 to 100000 Hz, found 50)");
  EXPECT_EQ(parse(R"({"fs": "2000"})", o).message(),
            R"(options: "fs" must be a number from 100 to 100000 Hz, found "2000")");
  EXPECT_EQ(parse(R"({"column": 1.5})", o).message(), R"(options: "column" must be an integer from 0 to 1000, found 1.5)");
  EXPECT_EQ(parse(R"({"strict": "yes"})", o).message(), R"(options: "strict" must be true or false, found "yes")");
  EXPECT_EQ(parse(R"({"label": 2})", o).message(), R"(options: "label" must be a string, found 2)");
  const Status unknown = parse(R"({"delim": ";"})", o);
  EXPECT_NE(unknown.message().find(R"(options: unknown key "delim")"), std::string::npos) << unknown.message();
  EXPECT_NE(unknown.message().find(R"("decimal", "header")"), std::string::npos) << unknown.message();
  const Status bad = parse("[1]", o);
  EXPECT_NE(bad.message().find("options: invalid JSON at character 1"), std::string::npos) << bad.message();
  EXPECT_NE(parse(R"({"fs": 2000, "fs": 3000})", o).message().find("given twice"), std::string::npos);
}

}  // namespace
}  // namespace railcm
