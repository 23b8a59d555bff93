#include "dobibs/io/reference_csv.hpp"

#include <cmath>
#include <sstream>
#include <vector>

#include "dobibs/io/csv.hpp"
#include "dobibs/io/input_file.hpp"

namespace dobibs {

namespace {

const char* const kPosition[4] = {"t", "x", "y", "z"};
const char* const kDerivative[12] = {"vx", "vy", "vz", "ax", "ay", "az",
                                     "jx", "jy", "jz", "sx", "sy", "sz"};

const char* const kHeaderHelp = "the header t,x,y,z[,yaw][,vx,vy,vz,ax,ay,az,jx,jy,jz,sx,sy,sz]";
constexpr const char* kExpected = "a reference CSV file t,x,y,z[,yaw][,vx..sz] (trajectory.path)";

std::string quoted(const std::string& s) { return "'" + visible_text(s) + "'"; }

/// Where each quantity is in a row: column index per name, -1 when absent.
struct Columns {
  int pos[4] = {-1, -1, -1, -1};
  int yaw = -1;
  int deriv[12] = {-1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1};
  std::vector<std::string> names;
};

Columns read_header(const std::vector<CsvField>& f, const std::string& line, int n,
                    const std::string& file) {
  Columns c;
  for (int i = 0; i < 4; ++i) {
    if (static_cast<size_t>(i) >= f.size() || f[static_cast<size_t>(i)].text != kPosition[i])
      throw ReferenceCsvError(
          file, n,
          static_cast<size_t>(i) < f.size() ? f[static_cast<size_t>(i)].column
                                            : static_cast<int>(line.size()) + 1,
          std::string(kHeaderHelp) + " (column " + std::to_string(i + 1) + " named '" +
              kPosition[i] + "')",
          "'" + (static_cast<size_t>(i) < f.size() ? f[static_cast<size_t>(i)].text : "") + "'");
    c.pos[i] = i;
  }
  for (size_t i = 4; i < f.size(); ++i) {
    const std::string& name = f[i].text;
    int* slot = nullptr;
    if (name == "yaw") slot = &c.yaw;
    for (int k = 0; k < 12; ++k)
      if (name == kDerivative[k]) slot = &c.deriv[k];
    if (!slot)
      throw ReferenceCsvError(file, n, f[i].column,
                              std::string(kHeaderHelp) +
                                  ": a column named yaw or one of "
                                  "vx..sz",
                              "'" + name + "'");
    if (*slot >= 0)
      throw ReferenceCsvError(file, n, f[i].column, "each column once", "'" + name + "' twice");
    *slot = static_cast<int>(i);
  }
  int given = 0;
  std::string missing;
  for (int k = 0; k < 12; ++k) {
    if (c.deriv[k] >= 0)
      ++given;
    else
      missing += std::string(missing.empty() ? "" : ",") + kDerivative[k];
  }
  if (given > 0 && given < 12)
    throw ReferenceCsvError(file, n, 1,
                            "all twelve derivative columns vx..sz or none (the reference either "
                            "interpolates given derivatives up to snap or smooths the positions)",
                            "missing " + missing);
  for (const auto& x : f) c.names.push_back(x.text);
  return c;
}

}  // namespace

ReferenceCsvError::ReferenceCsvError(const std::string& file, int line, int column,
                                     const std::string& expected, const std::string& got)
    : ConfigError(file + ":" + std::to_string(line) + ":" + std::to_string(column) +
                  ": reference CSV: expected " + expected + ", got " + got) {}

namespace {

/// The rows of a reference CSV, one line at a time (the rules of io/csv.hpp).
class ReferenceCsvParser {
 public:
  explicit ReferenceCsvParser(std::string file) : file_(std::move(file)) {}

  void line(const std::string& text, int n) {
    last_line_ = n;
    if (csv_skip_line(text)) return;
    if (const size_t bad = csv_control_character(text); bad != std::string::npos)
      throw ReferenceCsvError(
          file_, n, static_cast<int>(bad) + 1,
          "text fields separated by commas (no control characters)",
          "the control character " + csv_control_name(static_cast<unsigned char>(text[bad])));
    const std::vector<CsvField> f = csv_split(text).fields;
    if (!header_) {
      cols_ = read_header(f, text, n, file_);
      header_ = true;
      return;
    }
    if (f.size() != cols_.names.size()) {
      const int col = f.size() < cols_.names.size() ? static_cast<int>(text.size()) + 1
                                                    : f[cols_.names.size()].column;
      throw ReferenceCsvError(file_, n, col,
                              std::to_string(cols_.names.size()) + " columns as in the header",
                              std::to_string(f.size()) + " column" + (f.size() == 1 ? "" : "s"));
    }
    std::vector<double> v(f.size());
    for (size_t i = 0; i < f.size(); ++i) {
      const std::optional<double> x = csv_number(f[i].text);
      if (!x || !std::isfinite(*x))
        throw ReferenceCsvError(file_, n, f[i].column,
                                "a finite number in column '" + cols_.names[i] + "'",
                                quoted(f[i].text));
      v[i] = *x;
    }
    if (!s_.t.empty() && !(v[0] > s_.t.back())) {
      std::ostringstream prev;
      prev.precision(17);
      prev << s_.t.back();
      throw ReferenceCsvError(
          file_, n, f[0].column,
          "a time t greater than the previous row's " + prev.str() + " (strictly increasing)",
          quoted(f[0].text));
    }
    s_.t.push_back(v[0]);
    s_.p.emplace_back(v[static_cast<size_t>(cols_.pos[1])], v[static_cast<size_t>(cols_.pos[2])],
                      v[static_cast<size_t>(cols_.pos[3])]);
    if (cols_.yaw >= 0) s_.yaw.push_back(v[static_cast<size_t>(cols_.yaw)]);
    if (cols_.deriv[0] >= 0)
      for (int k = 0; k < 4; ++k)
        s_.derivatives[static_cast<size_t>(k)].emplace_back(
            v[static_cast<size_t>(cols_.deriv[3 * k])],
            v[static_cast<size_t>(cols_.deriv[3 * k + 1])],
            v[static_cast<size_t>(cols_.deriv[3 * k + 2])]);
  }

  SampledPath finish(bool empty_file) {
    if (!header_)
      throw ReferenceCsvError(file_, last_line_ + 1, 1, kHeaderHelp,
                              empty_file ? "an empty file" : "only blank or comment lines");
    if (s_.t.size() < 2)
      throw ReferenceCsvError(file_, last_line_ + 1, 1, "at least two data rows after the header",
                              std::to_string(s_.t.size()));
    return std::move(s_);
  }

 private:
  std::string file_;
  Columns cols_;
  SampledPath s_;
  bool header_ = false;
  int last_line_ = 0;
};

}  // namespace

SampledPath parse_reference_csv(const std::string& text, const std::string& file) {
  ReferenceCsvParser p(file);
  csv_for_each_line(text, [&](const std::string& line, int n) { p.line(line, n); });
  return p.finish(text.empty());
}

SampledPath load_reference_csv(const std::string& path) {
  InputFile f(path, kExpected, kMaxReferenceCsvBytes);
  ReferenceCsvParser p(path);
  std::string line;
  while (f.next_line(line, kMaxCsvLine)) p.line(line, static_cast<int>(f.line_number()));
  return p.finish(f.size() == 0);
}

}  // namespace dobibs
