#include "core/io/delimited_text.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/format.hpp"
#include "core/recording_limits.hpp"

namespace railcm {
namespace {

// What a line of numbers can hold: digits, signs, separators, exponents and blanks. A first line
// with anything else (a letter, a bracket) is text: a header, or a time written as text.
constexpr std::string_view kNumericBytes = "0123456789+-.,;eE \t\r";

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

std::string delimiter_name(char d) {
  switch (d) {
    case '\t': return "tab";
    case ' ': return "blanks";
    case 0: return "none (one field a line)";
    default: return std::string("'") + d + "'";
  }
}

std::string line_text(long long line) { return "line " + std::to_string(line); }

// Non-blank lines with their 1-based numbers; a UTF-8 byte order mark is skipped, CR LF ends a
// line as LF does.
class Lines {
 public:
  explicit Lines(std::string_view text) : text_(text) {
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") text_.remove_prefix(3);
  }
  bool next(std::string_view& line, long long& number) {
    while (pos_ <= text_.size()) {
      size_t end = text_.find('\n', pos_);
      if (end == std::string_view::npos) end = text_.size();
      line = trim(text_.substr(pos_, end - pos_));
      number = ++number_;
      pos_ = end + 1;
      if (!line.empty()) return true;
    }
    return false;
  }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  long long number_ = 0;
};

void split(std::string_view line, char delimiter, std::vector<std::string_view>& fields) {
  fields.clear();
  if (delimiter == 0) {
    fields.push_back(line);
  } else if (delimiter == ' ') {
    size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && is_blank(line[i])) ++i;
      const size_t start = i;
      while (i < line.size() && !is_blank(line[i])) ++i;
      if (i > start) fields.push_back(line.substr(start, i - start));
    }
  } else {
    size_t start = 0;
    for (size_t i = 0; i <= line.size(); ++i) {
      if (i == line.size() || line[i] == delimiter) {
        fields.push_back(trim(line.substr(start, i - start)));
        start = i + 1;
      }
    }
  }
}

// The field as from_chars reads it: no '+', '.' as the separator. False when it cannot be a
// number with this decimal separator.
bool normalized(std::string_view field, char decimal, std::string& buffer, std::string_view& out) {
  field = trim(field);
  if (!field.empty() && field.front() == '+') {
    field.remove_prefix(1);
    if (!field.empty() && (field.front() == '-' || field.front() == '+')) return false;
  }
  if (field.empty()) return false;
  const char other = decimal == ',' ? '.' : ',';
  if (field.find(other) != std::string_view::npos) return false;
  if (decimal == ',') {
    // A decimal comma has a digit on each side ("0,32", not ",32" or "5,"): a comma at the edge
    // of a number is more likely a delimiter beside a blank ("5,1\t,32").
    const size_t comma = field.find(',');
    const auto digit = [&](size_t i) { return i < field.size() && field[i] >= '0' && field[i] <= '9'; };
    if (comma != std::string_view::npos && (comma == 0 || !digit(comma - 1) || !digit(comma + 1))) return false;
    buffer.assign(field);
    std::replace(buffer.begin(), buffer.end(), ',', '.');
    out = buffer;
  } else {
    out = field;
  }
  return true;
}

bool parse_double(std::string_view field, char decimal, double& value) {
  std::string buffer;
  std::string_view s;
  if (!normalized(field, decimal, buffer, s)) return false;
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, value);
  return ec == std::errc() && ptr == end && std::isfinite(value);
}

// The whole field is number syntax (finite or not): the first line's test for a header.
bool looks_numeric(std::string_view field, char decimal) {
  std::string buffer;
  std::string_view s;
  if (!normalized(field, decimal, buffer, s)) return false;
  float value;
  const char* end = s.data() + s.size();
  return std::from_chars(s.data(), end, value).ptr == end;
}

// The unit written in a header field as "accel [g]" or "accel (m/s^2)": the text inside
// the last brackets, or empty.
std::string_view bracketed_unit(std::string_view name) {
  name = trim(name);
  if (name.size() < 2) return {};
  const char close = name.back();
  const char open = close == ']' ? '[' : close == ')' ? '(' : 0;
  if (!open) return {};
  const size_t start = name.rfind(open);
  if (start == std::string_view::npos) return {};
  return trim(name.substr(start + 1, name.size() - start - 2));
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
  return out;
}

// The spellings docs/functions.md lists (case does not matter).
bool parse_accel_unit(std::string_view text, AccelUnits& units) {
  const std::string u = lower(text);
  for (const char* s : {"m/s2", "m/s^2", "m/s\xC2\xB2", "m s-2", "m s^-2", "m*s^-2", "m\xC2\xB7s\xE2\x81\xBB\xC2\xB2"}) {
    if (u == s) return units = AccelUnits::kMetresPerSecondSquared, true;
  }
  for (const char* s : {"g", "gn", "g0"}) {
    if (u == s) return units = AccelUnits::kStandardGravity, true;
  }
  return false;
}

bool parse_time_unit(std::string_view text, TimeUnit& unit) {
  const std::string u = lower(text);
  if (u == "s") return unit = TimeUnit::kSecond, true;
  if (u == "ms") return unit = TimeUnit::kMillisecond, true;
  if (u == "us" || u == "\xC2\xB5s" || u == "\xCE\xBCs") return unit = TimeUnit::kMicrosecond, true;
  return false;
}

double seconds_per(TimeUnit unit) {
  return unit == TimeUnit::kMillisecond ? 1e-3 : unit == TimeUnit::kMicrosecond ? 1e-6 : 1.0;
}

// How precisely a time is written: one unit of its last digit ("0.0005" -> 1e-4, "1.5e-3" ->
// 1e-4; 0 for an integer, a count of ticks) and its significant digits.
struct TimeDigits {
  float unit;
  int significant;
};

TimeDigits time_digits(std::string_view field) {
  field = trim(field);
  int exponent = 0;
  const size_t e = field.find_first_of("eE");
  if (e != std::string_view::npos) {
    const size_t digits = e + 1 + (e + 1 < field.size() && field[e + 1] == '+');
    std::from_chars(field.data() + digits, field.data() + field.size(), exponent);
    field = field.substr(0, e);
  }
  const size_t point = field.find_first_of(".,");
  int significant = 0;
  bool leading = true;
  for (char c : field) {
    if (c < '0' || c > '9') continue;
    if (c != '0') leading = false;
    if (!leading) ++significant;
  }
  if (point == std::string_view::npos && e == std::string_view::npos) return {0.0f, significant};
  const int decimals = point == std::string_view::npos ? 0 : static_cast<int>(field.size() - point - 1);
  return {static_cast<float>(std::pow(10.0, exponent - decimals)), significant};
}

// How far a written time may be from the true one, for each time: one unit of its last digit
// when it is written to the column's finest digit (fixed decimals, "%.6f") or to 6 or more
// significant digits ("%g" stops there); a shorter text (0.0022 among 0.00133333) stopped because
// the digits after it are zeros, and is taken as exact.
std::vector<float> time_resolution(const std::vector<TimeDigits>& digits) {
  float finest = std::numeric_limits<float>::infinity();
  for (const TimeDigits& d : digits) {
    if (d.unit > 0) finest = std::min(finest, d.unit);
  }
  std::vector<float> out(digits.size());
  for (size_t i = 0; i < digits.size(); ++i) {
    const TimeDigits& d = digits[i];
    out[i] = d.unit > 0 && (d.significant >= 6 || d.unit <= finest * 1.0001f) ? d.unit : 0.0f;
  }
  return out;
}

// How one pass reads the file: the delimiter, and the decimal separator (0: from the fields,
// a ',' in a number making it a decimal comma).
struct Plan {
  char delimiter;
  char decimal;
  // A file without text (no header, no time written as text): every field must be a number, so
  // that a wrong delimiter cannot pass by leaving garbage in a column nobody reads.
  bool numbers_only = false;
};

struct PassOutput {
  std::vector<double> values;
  std::vector<double> times;      // seconds
  std::vector<long long> lines;   // of each sample, with a time column only
  std::vector<TimeDigits> time_digits;  // of each time as written, in seconds
  char decimal = '.';
  bool header = false;
};

class Pass {
 public:
  Pass(std::string_view text, const DelimitedTextOptions& options, Plan plan)
      : text_(text), options_(options), plan_(plan) {}

  Status run(PassOutput& out) {
    Lines lines(text_);
    std::string_view line, header_line;
    long long number = 0, header_number = 0;
    std::vector<std::string_view> fields;
    bool first = true;
    int expected_fields = -1;
    long long fields_line = 0;
    AccelUnits units = options_.units;
    TimeUnit column_time_unit = options_.time_unit;
    const bool by_name = !options_.column_name.empty() || !options_.time_column_name.empty();
    if (by_name && options_.header == HeaderMode::kAbsent) {
      return Status::Error("columns named need a header line, but the options say \"header\": false");
    }
    int named_index = -1;
    int time_index = options_.time_column - 1;
    std::vector<std::string_view> names;
    while (lines.next(line, number)) {
      split(line, plan_.delimiter, fields);
      const int n = static_cast<int>(fields.size());
      if (first) {
        first = false;
        const int index = options_.column == 0 ? n - 1 : std::min(options_.column, n) - 1;
        if (by_name || is_header(fields[index])) {  // read once the data lines show the field count
          out.header = true;
          header_line = line;
          header_number = number;
          continue;
        }
      }
      // Another delimiter inside a line ("0;1,5" under a "time,accel" header) would leave a
      // column that is not read holding two fields: refused.
      const char* foreign = plan_.delimiter == ';' ? "" : plan_.delimiter == '\t' || plan_.delimiter == ' ' ? ";" : ";\t";
      if (const size_t at = line.find_first_of(foreign); at != std::string_view::npos) {
        return Status::Error(line_text(number) + " holds " + delimiter_name(line[at]) + " where fields are split at " +
                             delimiter_name(plan_.delimiter) + (options_.delimiter ? "" : " (as detected)"));
      }
      if (expected_fields >= 0 && n != expected_fields) {
        return Status::Error(line_text(number) + " has " + std::to_string(n) + " fields where " +
                             (out.header ? "the header (line " + std::to_string(fields_line) + ") has "
                                         : std::string("earlier lines have ")) +
                             std::to_string(expected_fields) + delimiter_note());
      }
      if (expected_fields < 0 && out.header) {
        RAILCM_RETURN_IF_ERROR(header_fields(header_line, header_number, n, number, names));
        RAILCM_RETURN_IF_ERROR(named_column(names, options_.column_name, header_number, named_index));
        RAILCM_RETURN_IF_ERROR(named_column(names, options_.time_column_name, header_number, time_index));
      }
      const int index = named_index >= 0 ? named_index : options_.column == 0 ? n - 1 : options_.column - 1;
      if (index >= n) {
        return Status::Error(line_text(number) + " has " + std::to_string(n) + " fields, fewer than column " +
                             std::to_string(options_.column) + delimiter_note());
      }
      if (time_index >= n) {
        return Status::Error(line_text(number) + " has " + std::to_string(n) + " fields, fewer than time_column " +
                             std::to_string(options_.time_column) + delimiter_note());
      }
      if (time_index == index) {
        return Status::Error("the time column (" + std::to_string(time_index + 1) + ") is the samples' column");
      }
      if (expected_fields < 0) {
        expected_fields = n;
        fields_line = number;
        if (out.header) {
          fields_line = header_number;
          RAILCM_RETURN_IF_ERROR(header_units(names[index], header_number, units));
          if (time_index >= 0) {
            RAILCM_RETURN_IF_ERROR(header_time_unit(names[time_index], header_number, column_time_unit));
          }
        }
      }
      if (out.values.size() == static_cast<size_t>(kMaxRecordingSamples)) {
        return Status::TooLarge("holds more than " + std::to_string(kMaxRecordingSamples) +
                                " samples, the maximum recording length");
      }
      if (plan_.numbers_only) {
        for (int k = 0; k < n; ++k) {
          if (k == index || k == time_index) continue;
          RAILCM_RETURN_IF_ERROR(note_decimal(fields[k], number));
          if (!looks_numeric(fields[k], plan_.decimal ? plan_.decimal : decided_decimal())) {
            return Status::Error(line_text(number) + ", column " + std::to_string(k + 1) + ": " + quoted_excerpt(fields[k]) +
                                 " is not a number" + delimiter_note());
          }
        }
      }
      double value = 0;
      RAILCM_RETURN_IF_ERROR(number_field(fields[index], number, index, units == AccelUnits::kStandardGravity, value));
      out.values.push_back(units == AccelUnits::kStandardGravity ? value * kStandardGravity : value);
      if (time_index >= 0) {
        double t = 0;
        RAILCM_RETURN_IF_ERROR(number_field(fields[time_index], number, time_index, true, t));
        const double per = seconds_per(column_time_unit);
        out.times.push_back(t * per);
        out.lines.push_back(number);
        TimeDigits digits = time_digits(fields[time_index]);
        digits.unit = static_cast<float>(digits.unit * per);
        out.time_digits.push_back(digits);
      }
    }
    out.decimal = decided_decimal();
    return Status::Ok();
  }

 private:
  bool is_header(std::string_view value_field) const {
    if (options_.header != HeaderMode::kAuto) return options_.header == HeaderMode::kPresent;
    if (plan_.decimal) return !looks_numeric(value_field, plan_.decimal);
    return !looks_numeric(value_field, '.') && !looks_numeric(value_field, ',');
  }

  // The header's names, as many as the first data line has fields. Between blank-separated
  // columns a name may hold single blanks ("time [s]  accel [g]"): runs of two or more blanks
  // (or a tab) then separate the names.
  Status header_fields(std::string_view header, long long line, int n, long long data_line,
                       std::vector<std::string_view>& names) const {
    split(header, plan_.delimiter, names);
    if (static_cast<int>(names.size()) != n && plan_.delimiter == ' ') {
      names.clear();
      size_t i = 0;
      while (i < header.size()) {
        size_t end = i;
        while (end < header.size() && header[end] != '\t' &&
               !(header[end] == ' ' && end + 1 < header.size() && is_blank(header[end + 1]))) {
          ++end;
        }
        names.push_back(trim(header.substr(i, end - i)));
        i = end;
        while (i < header.size() && is_blank(header[i])) ++i;
      }
    }
    if (static_cast<int>(names.size()) != n) {
      return Status::Error(line_text(data_line) + " has " + std::to_string(n) + " fields where the header (line " +
                           std::to_string(line) + ") has " + std::to_string(names.size()) + delimiter_note());
    }
    return Status::Ok();
  }

  // The column whose header name is `name`, with or without its unit ("accel" finds
  // "accel [g]"); a name that two columns have is refused.
  static Status named_column(const std::vector<std::string_view>& names, const std::string& name, long long line,
                             int& index) {
    if (name.empty()) return Status::Ok();
    int found = -1;
    std::string known;
    for (size_t k = 0; k < names.size(); ++k) {
      const std::string_view full = trim(names[k]);
      const std::string_view unit = bracketed_unit(full);
      const std::string_view bare = unit.empty() ? full : trim(full.substr(0, full.rfind(full.back() == ']' ? '[' : '(')));
      known += (k ? ", " : "") + quoted_excerpt(full);
      if (full != name && bare != name) continue;
      if (found >= 0) {
        return Status::Error(line_text(line) + ", the header, has two columns named " + quoted_excerpt(name) + ": " +
                             std::to_string(found + 1) + " and " + std::to_string(k + 1));
      }
      found = static_cast<int>(k);
    }
    if (found < 0) {
      return Status::Error(line_text(line) + ", the header, has no column named " + quoted_excerpt(name) + " (it has " + known + ")");
    }
    index = found;
    return Status::Ok();
  }

  Status header_units(std::string_view name, long long line, AccelUnits& units) const {
    const std::string_view unit = bracketed_unit(name);
    if (unit.empty()) return Status::Ok();
    AccelUnits stated;
    if (!parse_accel_unit(unit, stated)) {
      return Status::Error(line_text(line) + ", the header " + quoted_excerpt(trim(name)) + " gives the unit " + quoted_excerpt(unit) +
                           ", not one of m/s2, m/s^2, m/s\xC2\xB2 or g (docs/functions.md lists the spellings)");
    }
    if (units != AccelUnits::kUnstated && units != stated) {
      return Status::Error(line_text(line) + ", the header " + quoted_excerpt(trim(name)) + " gives the unit " + quoted_excerpt(unit) +
                           " where the options say " + (units == AccelUnits::kStandardGravity ? "g" : "m/s2"));
    }
    units = stated;
    return Status::Ok();
  }

  Status header_time_unit(std::string_view name, long long line, TimeUnit& unit) const {
    const std::string_view text = bracketed_unit(name);
    if (text.empty()) return Status::Ok();
    TimeUnit stated;
    if (!parse_time_unit(text, stated)) {
      return Status::Error(line_text(line) + ", the time column's header " + quoted_excerpt(trim(name)) + " gives the unit " +
                           quoted_excerpt(text) + ", not one of s, ms or us");
    }
    if (unit != TimeUnit::kUnstated && unit != stated) {
      return Status::Error(line_text(line) + ", the time column's header " + quoted_excerpt(trim(name)) + " gives the unit " +
                           quoted_excerpt(text) + ", not the time_unit the options say");
    }
    unit = stated;
    return Status::Ok();
  }

  // A number field, as a float32 or (for times and values in g) a double.
  // With the decimal separator still open, a ',' in a number makes it a decimal comma, and a
  // file that writes both is refused naming one line of each.
  Status note_decimal(std::string_view field, long long line) {
    if (plan_.decimal) return Status::Ok();
    const bool comma = field.find(',') != std::string_view::npos;
    const bool point = field.find('.') != std::string_view::npos;
    if (comma && !comma_line_) comma_line_ = line, comma_field_ = std::string(trim(field));
    if (point && !point_line_) point_line_ = line, point_field_ = std::string(trim(field));
    if (comma_line_ && point_line_) {
      return Status::Error(line_text(point_line_) + " writes a decimal point (" + quoted_excerpt(point_field_) + ") and " +
                           line_text(comma_line_) + " a decimal comma (" + quoted_excerpt(comma_field_) +
                           "): give \"decimal\" in the options");
    }
    return Status::Ok();
  }

  Status number_field(std::string_view field, long long line, int index, bool as_double, double& value) {
    RAILCM_RETURN_IF_ERROR(note_decimal(field, line));
    const char decimal = plan_.decimal ? plan_.decimal : decided_decimal();
    bool ok;
    if (as_double) {
      ok = parse_double(field, decimal, value);
    } else {
      float f = 0;
      ok = parse_float32(field, decimal, f);
      value = f;
    }
    if (ok) return Status::Ok();
    std::string why = " is not a finite number";
    double probe;
    if (parse_double(field, decimal, probe)) why = " is beyond the float32 range";
    if (decimal == '.' && parse_double(field, ',', probe)) {
      why += " (with a decimal point; a decimal comma? give \"decimal\": \",\")";
    }
    return Status::Error(line_text(line) + ", column " + std::to_string(index + 1) + ": " + quoted_excerpt(trim(field)) + why);
  }

  char decided_decimal() const {
    if (plan_.decimal) return plan_.decimal;
    return comma_line_ ? ',' : '.';
  }

  std::string delimiter_note() const {
    return options_.delimiter ? "" : " (fields split at " + delimiter_name(plan_.delimiter) + ", as detected)";
  }

  std::string_view text_;
  const DelimitedTextOptions& options_;
  Plan plan_;
  long long comma_line_ = 0, point_line_ = 0;
  std::string comma_field_, point_field_;
};

// Whether some line holds one of `bytes` inside it (blanks at a line's ends, and blank lines,
// do not count: they separate nothing).
bool inside_some_line(std::string_view text, const char* bytes) {
  Lines lines(text);
  std::string_view line;
  long long number;
  while (lines.next(line, number)) {
    if (line.find_first_of(bytes) != std::string_view::npos) return true;
  }
  return false;
}

// The delimiter a line with text (a header) shows: its field count fixes the layout. Blanks
// are the delimiter only if the next line has blanks inside too ("accel [g]" over one column).
char delimiter_of_text_line(std::string_view line, std::string_view next_line, char decimal) {
  if (line.find(';') != std::string_view::npos) return ';';
  if (line.find('\t') != std::string_view::npos) return '\t';
  if (decimal != ',' && line.find(',') != std::string_view::npos) return ',';
  if (line.find(' ') != std::string_view::npos && next_line.find_first_of(" \t") != std::string_view::npos) return ' ';
  return 0;
}

std::string join_fields(std::string_view line, char delimiter, char decimal) {
  std::vector<std::string_view> fields;
  split(line, delimiter, fields);
  std::string out;
  for (size_t i = 0; i < fields.size(); ++i) {
    if (i) out += i + 1 == fields.size() ? " and " : ", ";
    std::string f(fields[i]);
    if (decimal == ',') std::replace(f.begin(), f.end(), ',', '.');
    out += f;
  }
  return out;
}

// The ambiguity of a header-less file whose only separator is ',': the first line with one,
// and how each reading sees it.
Status comma_ambiguity(std::string_view text) {
  Lines lines(text);
  std::string_view line;
  long long number = 0;
  while (lines.next(line, number) && line.find(',') == std::string_view::npos) {
  }
  return Status::Error(line_text(number) + " reads two ways: " + quoted_excerpt(line) + " is " + join_fields(line, ' ', ',') +
                       " with a decimal comma, or " + join_fields(line, ',', '.') +
                       " with ',' between fields; give \"decimal\" or \"delimiter\" in the options");
}

Status check_options(const DelimitedTextOptions& o) {
  if (o.delimiter && o.delimiter != ',' && o.delimiter != ';' && o.delimiter != '\t' && o.delimiter != ' ') {
    return Status::Error(std::string("delimiter '") + o.delimiter + "' is not ',', ';', tab or ' '");
  }
  if (o.decimal && o.decimal != '.' && o.decimal != ',') {
    return Status::Error(std::string("decimal '") + o.decimal + "' is not '.' or ','");
  }
  if (o.delimiter == ',' && o.decimal == ',') return Status::Error("delimiter and decimal cannot both be ','");
  if (o.column < 0) return Status::Error("column = " + std::to_string(o.column) + " must be >= 1 (or 0 for the last column)");
  if (o.time_column < 0) return Status::Error("time_column = " + std::to_string(o.time_column) + " must be >= 1");
  if (o.column && !o.column_name.empty()) return Status::Error("give column or column_name, not both");
  if (o.time_column && !o.time_column_name.empty()) return Status::Error("give time_column or time_column_name, not both");
  if (o.time_column && o.time_column == o.column) {
    return Status::Error("time_column " + std::to_string(o.time_column) + " is the samples' column");
  }
  if (!(o.fs >= 0) || !std::isfinite(o.fs)) return Status::Error("fs = " + fmt_num(o.fs) + " Hz must be > 0");
  return Status::Ok();
}

// The rate the times give, after checking they are uniform: each interval within 1 % of the
// median interval, plus the resolution of either time (times rounded to the digits a logger
// writes still pass); an interval over 1.5 times the median is a gap.
Status time_rate(const PassOutput& p, const DelimitedTextOptions& options, double& fs) {
  const size_t n = p.times.size();
  if (n < 2) {
    return Status::Error("the time column gives no rate: it needs at least 2 samples, found " + std::to_string(n));
  }
  std::vector<double> dt(n - 1);
  for (size_t i = 1; i < n; ++i) {
    dt[i - 1] = p.times[i] - p.times[i - 1];
    if (!(dt[i - 1] > 0)) {
      return Status::Error(line_text(p.lines[i]) + ": time " + fmt_num(p.times[i]) + " s is not after " +
                           fmt_num(p.times[i - 1]) + " s on " + line_text(p.lines[i - 1]) + " (times must increase)");
    }
  }
  const std::vector<float> resolution = time_resolution(p.time_digits);
  std::vector<double> sorted = dt;
  // The lower median: with few intervals, a gap must not become the nominal one.
  const size_t middle = (sorted.size() - 1) / 2;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(middle), sorted.end());
  const double nominal = sorted[middle];
  for (size_t i = 0; i < dt.size(); ++i) {
    const double tolerance = 0.01 * nominal + std::max(resolution[i], resolution[i + 1]);
    if (dt[i] > 1.5 * nominal && dt[i] - nominal > tolerance) {
      return Status::Error("a gap: " + line_text(p.lines[i + 1]) + " is " + fmt_num(dt[i]) + " s after " +
                           line_text(p.lines[i]) + ", " + fmt_num(dt[i] / nominal) + " sampling intervals of " +
                           fmt_num(nominal) + " s");
    }
    if (std::abs(dt[i] - nominal) > tolerance) {
      return Status::Error("non-uniform sampling: " + line_text(p.lines[i + 1]) + " is " + fmt_num(dt[i]) + " s after " +
                           line_text(p.lines[i]) + " where the sampling interval is " + fmt_num(nominal) +
                           " s (more than 1 % apart)");
    }
  }
  const double span = p.times.back() - p.times.front();
  fs = static_cast<double>(n - 1) / span;
  if (options.fs > 0) {
    // A written time is within half a unit of its last digit of the true one.
    const double relative = 0.001 + 0.5 * (resolution.front() + resolution.back()) / span;
    if (std::abs(fs - options.fs) > relative * options.fs) {
      return Status::Error("the time column gives fs = " + fmt_num(fs) + " Hz (lines " + std::to_string(p.lines.front()) +
                           " to " + std::to_string(p.lines.back()) + "), not the fs = " + fmt_num(options.fs) +
                           " Hz stated");
    }
  }
  return Status::Ok();
}

}  // namespace

bool parse_float32(std::string_view field, char decimal, float& value) {
  std::string buffer;
  std::string_view s;
  if (!normalized(field, decimal, buffer, s)) return false;
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, value);
  if (ptr != end) return false;
  if (ec == std::errc()) return std::isfinite(value);
  if (ec != std::errc::result_out_of_range) return false;
  // Out of float32's range: a magnitude below the smallest subnormal rounds to zero, one above
  // FLT_MAX is refused.
  double wide;
  const auto [wide_ptr, wide_ec] = std::from_chars(s.data(), end, wide);
  if (wide_ec != std::errc() || wide_ptr != end || std::abs(wide) > std::numeric_limits<float>::max()) return false;
  value = std::signbit(wide) ? -0.0f : 0.0f;
  return true;
}

Status read_delimited_text(std::string_view text, const DelimitedTextOptions& options, DelimitedTextReading& out) {
  RAILCM_RETURN_IF_ERROR(check_options(options));
  Lines lines(text);
  std::string_view first_line;
  long long first_number = 0;
  const bool any = lines.next(first_line, first_number);
  const bool text_line = any && first_line.find_first_not_of(kNumericBytes) != std::string_view::npos;
  const bool header_line = text_line || options.header == HeaderMode::kPresent;
  Plan plan{options.delimiter, options.decimal, any && !header_line};
  bool comma_case = false;  // header-less, ',' the only separator, neither option given
  if (!plan.delimiter && header_line) {
    std::string_view next_line;
    long long next_number;
    lines.next(next_line, next_number);
    plan.delimiter = delimiter_of_text_line(first_line, next_line, options.decimal);
  } else if (!plan.delimiter && any) {
    if (inside_some_line(text, ";")) {
      plan.delimiter = ';';
    } else if (inside_some_line(text, "\t")) {
      plan.delimiter = '\t';
    } else if (options.decimal != ',' && inside_some_line(text, ",")) {
      plan.delimiter = ',';
      comma_case = !options.decimal;
    } else if (inside_some_line(text, " ")) {
      plan.delimiter = ' ';
    }
  }
  if (!plan.decimal && plan.delimiter == ',') plan.decimal = '.';

  PassOutput pass;
  Status status = Pass(text, options, plan).run(pass);
  if (comma_case && status.kind() != Status::Kind::kTooLarge) {
    PassOutput rival;
    const bool rival_reads = Pass(text, options, Plan{' ', ',', true}).run(rival).ok();
    // Both readings giving the same samples (and times) is no ambiguity.
    if (rival_reads && status.ok() && (rival.values != pass.values || rival.times != pass.times)) {
      return comma_ambiguity(text);
    }
    if (rival_reads && !status.ok()) {
      return Status::Error(status.message() +
                           "; with a decimal comma every line would read as numbers: give \"decimal\": \",\" if so");
    }
  }
  RAILCM_RETURN_IF_ERROR(status);
  double fs = 0;
  if (options.time_column || !options.time_column_name.empty()) RAILCM_RETURN_IF_ERROR(time_rate(pass, options, fs));
  out.samples = Eigen::Map<const Vec>(pass.values.data(), static_cast<Eigen::Index>(pass.values.size()));
  out.fs = fs;
  out.delimiter = plan.delimiter;
  out.decimal = pass.decimal;
  out.header = pass.header;
  return Status::Ok();
}

}  // namespace railcm
