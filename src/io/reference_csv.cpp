#include "dobibs/io/reference_csv.hpp"

#include <sstream>
#include <vector>

#include "csv_fields.hpp"

namespace dobibs {

namespace {

const char* const kPosition[4] = {"t", "x", "y", "z"};
const char* const kDerivative[12] = {"vx", "vy", "vz", "ax", "ay", "az",
                                     "jx", "jy", "jz", "sx", "sy", "sz"};

const char* const kHeaderHelp = "the header t,x,y,z[,yaw][,vx,vy,vz,ax,ay,az,jx,jy,jz,sx,sy,sz]";

/// Where each quantity is in a row: column index per name, -1 when absent.
struct Columns {
  int pos[4] = {-1, -1, -1, -1};
  int yaw = -1;
  int deriv[12] = {-1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1};
  std::vector<std::string> names;
};

Columns read_header(const std::vector<csv::Field>& f, const std::string& line, int n,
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

SampledPath parse_reference_csv(const std::string& text, const std::string& file) {
  std::istringstream in(text);
  std::string line;
  int n = 0;
  bool header = false;
  Columns cols;
  SampledPath s;
  while (std::getline(in, line)) {
    ++n;
    if (csv::skip(line)) continue;
    const std::vector<csv::Field> f = csv::fields(line);
    if (!header) {
      cols = read_header(f, line, n, file);
      header = true;
      continue;
    }
    if (f.size() != cols.names.size()) {
      const int col = f.size() < cols.names.size() ? static_cast<int>(line.size()) + 1
                                                   : f[cols.names.size()].column;
      throw ReferenceCsvError(file, n, col,
                              std::to_string(cols.names.size()) + " columns as in the header",
                              std::to_string(f.size()) + " column" + (f.size() == 1 ? "" : "s"));
    }
    std::vector<double> v(f.size());
    for (size_t i = 0; i < f.size(); ++i) {
      const std::optional<double> x = csv::number(f[i].text);
      if (!x)
        throw ReferenceCsvError(file, n, f[i].column,
                                "a finite number in column '" + cols.names[i] + "'",
                                "'" + f[i].text + "'");
      v[i] = *x;
    }
    if (!s.t.empty() && !(v[0] > s.t.back())) {
      std::ostringstream prev;
      prev.precision(17);
      prev << s.t.back();
      throw ReferenceCsvError(
          file, n, f[0].column,
          "a time t greater than the previous row's " + prev.str() + " (strictly increasing)",
          "'" + f[0].text + "'");
    }
    s.t.push_back(v[0]);
    s.p.emplace_back(v[static_cast<size_t>(cols.pos[1])], v[static_cast<size_t>(cols.pos[2])],
                     v[static_cast<size_t>(cols.pos[3])]);
    if (cols.yaw >= 0) s.yaw.push_back(v[static_cast<size_t>(cols.yaw)]);
    if (cols.deriv[0] >= 0)
      for (int k = 0; k < 4; ++k)
        s.derivatives[static_cast<size_t>(k)].emplace_back(
            v[static_cast<size_t>(cols.deriv[3 * k])],
            v[static_cast<size_t>(cols.deriv[3 * k + 1])],
            v[static_cast<size_t>(cols.deriv[3 * k + 2])]);
  }
  if (!header) throw ReferenceCsvError(file, n + 1, 1, kHeaderHelp, "an empty file");
  if (s.t.size() < 2)
    throw ReferenceCsvError(file, n + 1, 1, "at least two data rows after the header",
                            std::to_string(s.t.size()));
  return s;
}

SampledPath load_reference_csv(const std::string& path) {
  return parse_reference_csv(read_text_file(path), path);
}

}  // namespace dobibs
