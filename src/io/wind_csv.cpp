#include "dobibs/io/wind_csv.hpp"

#include <fstream>
#include <sstream>
#include <vector>

#include "csv_fields.hpp"

namespace dobibs {

namespace {

const char* const kColumns[4] = {"t", "wn", "we", "wd"};

std::string column_list() { return "4 columns t, wn, we, wd"; }

}  // namespace

WindCsvError::WindCsvError(const std::string& file, int line, int column,
                           const std::string& expected, const std::string& got)
    : ConfigError(file + ":" + std::to_string(line) + ":" + std::to_string(column) +
                  ": wind CSV: expected " + expected + ", got " + got) {}

WindSeries parse_wind_csv(const std::string& text, const std::string& file) {
  std::istringstream in(text);
  std::string line;
  int n = 0;
  bool header = false;
  WindSeries s;
  while (std::getline(in, line)) {
    ++n;
    if (csv::skip(line)) continue;
    const std::vector<csv::Field> f = csv::fields(line);
    if (!header) {
      for (size_t i = 0; i < 4; ++i) {
        if (i >= f.size())
          throw WindCsvError(
              file, n, static_cast<int>(line.size()) + 1,
              "the header t,wn,we,wd (missing column '" + std::string(kColumns[i]) + "')",
              "'" + line + "'");
        if (f[i].text != kColumns[i])
          throw WindCsvError(file, n, f[i].column,
                             "column " + std::to_string(i + 1) + " named '" + kColumns[i] +
                                 "' (header t,wn,we,wd)",
                             "'" + f[i].text + "'");
      }
      if (f.size() > 4)
        throw WindCsvError(file, n, f[4].column, "the header t,wn,we,wd and no more columns",
                           "'" + f[4].text + "'");
      header = true;
      continue;
    }
    if (f.size() != 4) {
      const int col = f.size() < 4 ? static_cast<int>(line.size()) + 1 : f[4].column;
      throw WindCsvError(file, n, col, column_list(),
                         std::to_string(f.size()) + " column" + (f.size() == 1 ? "" : "s"));
    }
    double v[4];
    for (size_t i = 0; i < 4; ++i) {
      const std::optional<double> x = csv::number(f[i].text);
      if (!x)
        throw WindCsvError(file, n, f[i].column,
                           "a finite number in column '" + std::string(kColumns[i]) + "'",
                           "'" + f[i].text + "'");
      v[i] = *x;
    }
    if (!s.t.empty() && !(v[0] > s.t.back())) {
      std::ostringstream prev;
      prev.precision(17);
      prev << s.t.back();
      throw WindCsvError(
          file, n, f[0].column,
          "a time t greater than the previous row's " + prev.str() + " (strictly increasing)",
          "'" + f[0].text + "'");
    }
    s.t.push_back(v[0]);
    s.w.emplace_back(v[1], v[2], v[3]);
  }
  if (!header) throw WindCsvError(file, n + 1, 1, "the header t,wn,we,wd", "an empty file");
  if (s.t.empty())
    throw WindCsvError(file, n + 1, 1, "at least one data row after the header", "none");
  return s;
}

WindSeries load_wind_csv(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f)
    throw ConfigError(path + ": wind CSV: cannot read the file (expected a CSV file t,wn,we,wd)");
  std::ostringstream ss;
  ss << f.rdbuf();
  return parse_wind_csv(ss.str(), path);
}

}  // namespace dobibs
