#include "dobibs/io/wind_csv.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <vector>

#include "dobibs/io/csv.hpp"
#include "dobibs/io/input_file.hpp"

namespace dobibs {

namespace {

const char* const kColumns[4] = {"t", "wn", "we", "wd"};
constexpr const char* kExpected = "a wind CSV file t,wn,we,wd (wind.csv.path)";

std::string quoted(const std::string& s) { return "'" + visible_text(s) + "'"; }

/// The rows of a wind CSV, one line at a time.
class WindCsvParser {
 public:
  explicit WindCsvParser(std::string file) : file_(std::move(file)) {}

  void line(const std::string& text, int n) {
    last_line_ = n;
    if (csv_skip_line(text)) return;
    if (const size_t bad = csv_control_character(text); bad != std::string::npos)
      throw WindCsvError(
          file_, n, static_cast<int>(bad) + 1,
          "text fields separated by commas (no control characters)",
          "the control character " + csv_control_name(static_cast<unsigned char>(text[bad])));
    const CsvLine f = csv_split(text);
    if (!header_) {
      header(f, text, n);
      return;
    }
    if (f.fields.size() != 4) {
      const int col = f.fields.size() < 4 ? static_cast<int>(text.size()) + 1 : f.fields[4].column;
      throw WindCsvError(
          file_, n, col, "4 columns t, wn, we, wd",
          std::to_string(f.fields.size()) + " column" + (f.fields.size() == 1 ? "" : "s"));
    }
    double v[4];
    for (size_t i = 0; i < 4; ++i) {
      const CsvField& x = f.fields[i];
      const auto parsed = csv_number(x.text);
      if (!parsed || !std::isfinite(*parsed))
        throw WindCsvError(file_, n, x.column,
                           "a finite number in column '" + std::string(kColumns[i]) + "'",
                           quoted(x.text));
      v[i] = *parsed;
      // Physical bounds: a time within +-1e9 s, a wind speed of at most 1000 m/s per axis
      // (far above any atmospheric wind; larger values overflow the drag and the trace).
      const double bound = i == 0 ? kMaxWindCsvTime : kMaxWindCsvSpeed;
      if (!(std::abs(v[i]) <= bound))
        throw WindCsvError(file_, n, x.column,
                           i == 0 ? "a time t in [-1e9, 1e9] s"
                                  : "a wind speed in [-1000, 1000] m/s in column '" +
                                        std::string(kColumns[i]) + "'",
                           quoted(x.text));
    }
    if (!s_.t.empty() && !(v[0] > s_.t.back())) {
      std::ostringstream prev;
      prev.precision(17);
      prev << s_.t.back();
      throw WindCsvError(
          file_, n, f.fields[0].column,
          "a time t greater than the previous row's " + prev.str() + " (strictly increasing)",
          quoted(f.fields[0].text));
    }
    s_.t.push_back(v[0]);
    s_.w.emplace_back(v[1], v[2], v[3]);
  }

  WindSeries finish(bool empty_file) {
    if (!header_)
      throw WindCsvError(file_, last_line_ + 1, 1, "the header t,wn,we,wd",
                         empty_file ? "an empty file" : "only blank or comment lines");
    if (s_.t.empty())
      throw WindCsvError(file_, last_line_ + 1, 1, "at least one data row after the header",
                         "none");
    return std::move(s_);
  }

 private:
  void header(const CsvLine& f, const std::string& text, int n) {
    for (size_t i = 0; i < 4; ++i) {
      if (i >= f.fields.size())
        throw WindCsvError(
            file_, n, static_cast<int>(text.size()) + 1,
            "the header t,wn,we,wd (missing column '" + std::string(kColumns[i]) + "')",
            quoted(text));
      if (f.fields[i].text != kColumns[i])
        throw WindCsvError(
            file_, n, f.fields[i].column,
            "column " + std::to_string(i + 1) + " named '" + kColumns[i] + "' (header t,wn,we,wd)",
            quoted(f.fields[i].text));
    }
    if (f.fields.size() > 4)
      throw WindCsvError(file_, n, f.fields[4].column, "the header t,wn,we,wd and no more columns",
                         quoted(f.fields[4].text));
    header_ = true;
  }

  std::string file_;
  WindSeries s_;
  bool header_ = false;
  int last_line_ = 0;
};

}  // namespace

WindCsvError::WindCsvError(const std::string& file, int line, int column,
                           const std::string& expected, const std::string& got)
    : ConfigError(file + ":" + std::to_string(line) + ":" + std::to_string(column) +
                  ": wind CSV: expected " + expected + ", got " + got) {}

WindSeries parse_wind_csv(const std::string& text, const std::string& file) {
  WindCsvParser p(file);
  csv_for_each_line(text, [&](const std::string& line, int n) { p.line(line, n); });
  return p.finish(text.empty());
}

WindSeries load_wind_csv(const std::string& path) {
  InputFile f(path, kExpected, kMaxWindCsvBytes);
  WindCsvParser p(path);
  std::string line;
  while (f.next_line(line, kMaxCsvLine)) p.line(line, static_cast<int>(f.line_number()));
  return p.finish(f.size() == 0);
}

}  // namespace dobibs
