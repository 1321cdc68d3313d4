#include "core/io/delimited_text.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <iterator>
#include <random>
#include <string>

#include "core/io/delimited_text_options.hpp"
#include "core/recording_limits.hpp"

namespace railcm {
namespace {

// The samples of `text` read with the JSON options (empty: none), or the error message.
struct Read {
  Status status = Status::Ok();
  DelimitedTextReading reading;
};

Read read(std::string_view text, std::string_view json = "{}", int column = 0) {
  Read r;
  DelimitedTextOptions options;
  r.status = parse_delimited_text_options(json, options);
  if (column) options.column = column;
  if (r.status.ok()) r.status = read_delimited_text(text, options, r.reading);
  return r;
}

bool has(const Status& s, std::string_view fragment) { return s.message().find(fragment) != std::string::npos; }

TEST(DelimitedText, PlainCommaFilesReadAsBefore) {
  Read r = read("time,accel\r\n0,1.5\r\n0.0005,-2\r\n\r\n");
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  ASSERT_EQ(r.reading.samples.size(), 2);
  EXPECT_EQ(r.reading.samples[1], -2);
  EXPECT_EQ(r.reading.delimiter, ',');
  EXPECT_TRUE(r.reading.header);
  r = read("0;7\n1;8\n", "{}", 1);
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  EXPECT_EQ(r.reading.samples[1], 1);
  r = read("3\n4\n");
  ASSERT_TRUE(r.status.ok());
  EXPECT_EQ(r.reading.samples.size(), 2);
  r = read("t,a\n0,1\n1,abc\n");
  EXPECT_TRUE(has(r.status, "line 3, column 2: 'abc'")) << r.status.message();
  EXPECT_TRUE(has(read("0,1\n1\n").status, "line 2 has 1 fields"));
  EXPECT_TRUE(has(read("0,1\n", "{}", 3).status, "fewer than column 3"));
}

TEST(DelimitedText, DecimalCommaWithAHeaderOrAnotherDelimiter) {
  // The issue's example: a one-field header fixes one field a line, so ',' is a decimal comma.
  Read r = read("accel\n0,12\n-0,5\n1,25");
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  ASSERT_EQ(r.reading.samples.size(), 3);
  EXPECT_EQ(r.reading.samples[0], static_cast<double>(0.12f));
  EXPECT_EQ(r.reading.samples[1], -0.5);
  EXPECT_EQ(r.reading.decimal, ',');
  for (const char* text : {"time;accel\n0;1,5\n0,0005;-2,25\n", "time\taccel\n0\t1,5\n0,0005\t-2,25\n",
                           "0;1,5\n0,0005;-2,25\n", "time accel\n0  1,5\n0,0005 -2,25\n"}) {
    r = read(text);
    ASSERT_TRUE(r.status.ok()) << text << ": " << r.status.message();
    ASSERT_EQ(r.reading.samples.size(), 2) << text;
    EXPECT_EQ(r.reading.samples[0], 1.5) << text;
    EXPECT_EQ(r.reading.samples[1], -2.25) << text;
  }
}

TEST(DelimitedText, AmbiguousCommaIsRefusedNamingTheLineAndBothReadings) {
  const Read r = read("0,12\n-0,5\n1,25");
  ASSERT_FALSE(r.status.ok());
  EXPECT_TRUE(has(r.status, "line 1")) << r.status.message();
  EXPECT_TRUE(has(r.status, "0.12")) << r.status.message();
  EXPECT_TRUE(has(r.status, "0 and 12")) << r.status.message();
  // The options say which.
  Read one = read("0,12\n-0,5\n1,25", R"({"decimal": ","})");
  ASSERT_TRUE(one.status.ok()) << one.status.message();
  EXPECT_EQ(one.reading.samples[2], 1.25);
  Read two = read("0,12\n-0,5\n1,25", R"({"delimiter": ","})");
  ASSERT_TRUE(two.status.ok()) << two.status.message();
  EXPECT_EQ(two.reading.samples[2], 25);
  // A column past the first settles it too: one field a line has no column 2.
  Read second = read("1,2\n3,4\n", "{}", 2);
  ASSERT_TRUE(second.status.ok()) << second.status.message();
  EXPECT_EQ(second.reading.samples[1], 4);
}

TEST(DelimitedText, AnotherDelimiterInsideALineIsRefused) {
  // The header fixes ','; "0;1,5" would give '0;1' (not read) and 5.
  const Status s = read("time,accel\n0;1,5\n").status;
  EXPECT_TRUE(has(s, "line 2 holds ';' where fields are split at ','")) << s.message();
  EXPECT_TRUE(has(read("time,accel\n0\t1,5\n").status, "line 2 holds tab"));
  EXPECT_TRUE(read("time accel\n0\t1,5\n").status.ok());  // blanks: tabs are blanks
}

TEST(DelimitedText, ColumnsByHeaderName) {
  const std::string text = "Zeit [ms];x;Beschleunigung [g];y\n0;7;1;8\n0,5;7;-0,5;8\n1;7;2;8\n";
  Read r = read(text, R"({"column_name": "Beschleunigung", "time_column_name": "Zeit"})");
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  ASSERT_EQ(r.reading.samples.size(), 3);
  EXPECT_EQ(r.reading.samples[1], -0.5 * kStandardGravity);
  EXPECT_NEAR(r.reading.fs, 2000, 1e-9);
  EXPECT_TRUE(read(text, R"({"column_name": "Beschleunigung [g]"})").status.ok());
  const Status missing = read(text, R"({"column_name": "accel"})").status;
  EXPECT_TRUE(has(missing, "line 1, the header, has no column named 'accel' (it has 'Zeit [ms]', 'x',")) << missing.message();
  EXPECT_TRUE(has(read("a,a\n1,2\n", R"({"column_name": "a"})").status, "two columns named 'a': 1 and 2"));
  EXPECT_TRUE(has(read(text, R"({"column_name": "x", "column": 2})").status, "not both"));
  EXPECT_TRUE(has(read(text, R"({"column_name": "x", "header": false})").status, "need a header line"));
}

TEST(DelimitedText, MixedDecimalSeparatorsAreRefused) {
  const Status s = read("a;b\n0;1,5\n1;2.5\n").status;
  EXPECT_TRUE(has(s, "line 3 writes a decimal point ('2.5')")) << s.message();
  EXPECT_TRUE(has(s, "line 2 a decimal comma ('1,5')")) << s.message();
}

TEST(DelimitedText, BomCrlfAndUnits) {
  Read r = read("\xEF\xBB\xBFtime;accel [g]\r\n0;1\r\n0,001;-0,5\r\n");
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  EXPECT_EQ(r.reading.samples[0], kStandardGravity);
  EXPECT_EQ(r.reading.samples[1], -0.5 * kStandardGravity);
  r = read("a\n2\n", R"({"units": "g"})");
  ASSERT_TRUE(r.status.ok());
  EXPECT_EQ(r.reading.samples[0], 2 * kStandardGravity);
  EXPECT_TRUE(has(read("t,a (mV)\n0,1\n").status, "'mV'"));
  EXPECT_TRUE(has(read("t,a [g]\n0,1\n", R"({"units": "m/s2"})").status, "where the options say m/s2"));
}

TEST(DelimitedText, TimeColumnGivesAndChecksTheRate) {
  std::string text = "time [ms];accel\n";
  for (int i = 0; i < 100; ++i) text += std::to_string(i) + ",5;" + std::to_string(i) + "\n";  // 1 ms apart
  Read r = read(text, R"({"time_column": 1})");
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  EXPECT_NEAR(r.reading.fs, 1000, 1e-9);
  EXPECT_TRUE(read(text, R"({"time_column": 1, "fs": 1000})").status.ok());
  EXPECT_TRUE(has(read(text, R"({"time_column": 1, "fs": 2000})").status, "fs = 1000 Hz"));
  // Rounded times as a logger writes them at 3 kHz still pass.
  std::string rounded = "t,a\n";
  char line[64];
  for (int i = 0; i < 300; ++i) std::snprintf(line, sizeof line, "%.6f,%d\n", i / 3000.0, i), rounded += line;
  r = read(rounded, R"({"time_column": 1, "fs": 3000})");
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  EXPECT_NEAR(r.reading.fs, 3000, 3);
  const Status gap = read("t,a\n0,1\n0.001,2\n0.002,3\n0.005,4\n0.006,5\n", R"({"time_column": 1})").status;
  EXPECT_TRUE(has(gap, "a gap: line 5")) << gap.message();
  const Status uneven = read("t,a\n0,1\n0.001,2\n0.0022,3\n0.003,4\n0.004,5\n", R"({"time_column": 1})").status;
  EXPECT_TRUE(has(uneven, "non-uniform sampling: line 4")) << uneven.message();
  const Status back = read("t,a\n0,1\n0.001,2\n0.001,3\n", R"({"time_column": 1})").status;
  EXPECT_TRUE(has(back, "line 4")) << back.message();
}

TEST(DelimitedText, Float32NearestToTheText) {
  // Halfway between 1 and the next float32, plus a little: a double rounds it to the halfway
  // point and then to 1 (ties to even); the nearest float32 is the next one up.
  float f = 0;
  ASSERT_TRUE(parse_float32("1.000000059604644775390625000000000001", '.', f));
  EXPECT_EQ(f, std::nextafter(1.0f, 2.0f));
  ASSERT_TRUE(parse_float32("1,000000059604644775390625", ',', f));
  EXPECT_EQ(f, 1.0f);  // exactly halfway: to even
  ASSERT_TRUE(parse_float32("+1e-50", '.', f));
  EXPECT_EQ(f, 0.0f);
  EXPECT_FALSE(parse_float32("1e39", '.', f));
  EXPECT_FALSE(parse_float32("inf", '.', f));
  EXPECT_FALSE(parse_float32("+-1", '.', f));
  EXPECT_FALSE(parse_float32("1.5", ',', f));
  EXPECT_TRUE(has(read("a\n1e39\n").status, "beyond the float32 range"));
}

// Random text over the bytes that matter (separators, signs, digits, line ends, a letter):
// never a crash, and what is accepted reads the same again with the detected delimiter and
// decimal separator given, every sample finite.
TEST(DelimitedText, RandomTextIsReadConsistentlyOrRefused) {
  std::mt19937 rng(20260306);
  const std::string alphabet = "0123456789,,,;;..\t  -+eE\n\n\n\r\xEF\xBB\xBFx[g]";
  const std::string numeric = "0123456789012345,,,;..\t  -\n\n\n";  // half the trials: numbers only
  const char* option_sets[] = {"{}", R"({"time_column": 1})", R"({"column": 2})", R"({"header": false})",
                               R"({"decimal": ","})", R"({"delimiter": " "})", R"({"units": "g"})"};
  int accepted = 0, refused = 0, headerless = 0;
  for (int trial = 0; trial < 40000; ++trial) {
    std::string text;
    const int length = static_cast<int>(rng() % 60);
    const std::string& bytes = trial % 2 ? numeric : alphabet;
    for (int i = 0; i < length; ++i) text += bytes[rng() % bytes.size()];
    const char* json = option_sets[rng() % std::size(option_sets)];
    const Read r = read(text, json);
    if (!r.status.ok()) {
      ++refused;
      EXPECT_FALSE(r.status.message().empty());
      continue;
    }
    ++accepted;
    for (Eigen::Index i = 0; i < r.reading.samples.size(); ++i) ASSERT_TRUE(std::isfinite(r.reading.samples[i])) << text;
    DelimitedTextOptions again;
    ASSERT_TRUE(parse_delimited_text_options(json, again).ok());
    if (r.reading.delimiter) again.delimiter = r.reading.delimiter;
    again.decimal = r.reading.decimal;
    DelimitedTextReading second;
    const Status s = read_delimited_text(text, again, second);
    ASSERT_TRUE(s.ok()) << "'" << text << "' " << json << ": " << s.message();
    ASSERT_EQ(second.samples.size(), r.reading.samples.size()) << text;
    for (Eigen::Index i = 0; i < second.samples.size(); ++i) ASSERT_EQ(second.samples[i], r.reading.samples[i]) << text;
    // Never ambiguous: in a file of numbers only (no header, no text fields, whose layout the
    // documented priorities settle), every other delimiter and decimal separator either fails
    // or reads the same samples.
    if (r.reading.header || text.find_first_not_of("0123456789+-.,;eE \t\r\n") != std::string::npos) continue;
    ++headerless;
    for (const char* d : {",", ";", "\\t", " "}) {
      for (const char* p : {".", ","}) {
        if (std::string(d) == "," && std::string(p) == ",") continue;
        const std::string other = std::string("{\"delimiter\": \"") + d + "\", \"decimal\": \"" + p +
                                  "\", \"header\": false" + (std::string(json) == "{}" ? "}" : ", " + std::string(json + 1));
        const Read o = read(text, other);
        if (!o.status.ok()) continue;
        ASSERT_EQ(o.reading.samples.size(), r.reading.samples.size()) << "'" << text << "' " << json << " vs " << other;
        for (Eigen::Index i = 0; i < o.reading.samples.size(); ++i) {
          ASSERT_EQ(o.reading.samples[i], r.reading.samples[i]) << "'" << text << "' " << json << " vs " << other;
        }
      }
    }
  }
  std::printf("random texts: %d accepted (%d of numbers only, checked against every other reading), %d refused\n",
              accepted, headerless, refused);
  EXPECT_GT(accepted, 1000);
  EXPECT_GT(headerless, 1000);
  EXPECT_GT(refused, 1000);
}

TEST(DelimitedText, TooManySamples) {
  std::string text;
  text.reserve(2 * (kMaxRecordingSamples + 1));
  for (long long i = 0; i <= kMaxRecordingSamples; ++i) text += "1\n";
  const Status s = read(text).status;
  EXPECT_EQ(s.kind(), Status::Kind::kTooLarge) << s.message();
}

}  // namespace
}  // namespace railcm
