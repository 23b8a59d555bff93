// libFuzzer target for the CSV readers: the wind CSV (io/wind_csv.hpp) and eval-controller's CSV
// of states (src/cli/eval_controller.cpp), on any bytes.
//
// Every input is tried three ways:
//   1. parse_wind_csv on the text, and load_wind_csv on the same bytes written to a file: the
//      string parser and the streaming file reader (io/input_file.hpp: blocks, lines, a
//      byte-order mark) must agree, accepting the same series or rejecting with the same message;
//      an accepted series must hold the documented invariants (at least one row, t finite and
//      strictly increasing, every value within its bounds);
//   2. the bytes as a CSV of states for `dobibs-sim eval-controller FILE -o OUT` on the bundled
//      scenario: bad input is a ConfigError, nothing else; an accepted input gives one output row
//      per data row.
// Any other exception, a crash, a sanitizer report, a hang or a leak is a finding.
//
// Build: scripts/hardening.sh (clang, -fsanitize=fuzzer,address,undefined; -DDOBIBS_FUZZ=ON).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>

#include "dobibs/cli/commands.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/csv.hpp"
#include "dobibs/io/wind_csv.hpp"
#include "fuzz_util.hpp"

namespace {

using dobibs::ConfigError;

std::string describe(const dobibs::WindSeries& s) {
  std::ostringstream o;
  o.precision(17);
  for (std::size_t i = 0; i < s.t.size(); ++i)
    o << s.t[i] << ' ' << s.w[i].x() << ' ' << s.w[i].y() << ' ' << s.w[i].z() << '\n';
  return o.str();
}

void wind(const std::string& text) {
  std::string from_text, from_file;
  bool ok_text = false, ok_file = false;
  try {
    const dobibs::WindSeries s = dobibs::parse_wind_csv(text, "w.csv");
    ok_text = true;
    if (s.t.empty() || s.t.size() != s.w.size()) fuzz::finding("accepted an empty wind series");
    for (std::size_t i = 0; i < s.t.size(); ++i) {
      if (!std::isfinite(s.t[i]) || std::abs(s.t[i]) > dobibs::kMaxWindCsvTime ||
          !s.w[i].allFinite() || s.w[i].cwiseAbs().maxCoeff() > dobibs::kMaxWindCsvSpeed)
        fuzz::finding("accepted a wind value out of bounds", describe(s));
      if (i > 0 && !(s.t[i] > s.t[i - 1]))
        fuzz::finding("accepted wind times that do not increase", describe(s));
    }
    from_text = describe(s);
  } catch (const ConfigError& e) {
    from_text = e.what();
  }
  static const std::string path = fuzz::scratch("w.csv");
  if (!fuzz::write_file(path, text)) return;
  try {
    from_file = describe(dobibs::load_wind_csv(path));
    ok_file = true;
  } catch (const ConfigError& e) {
    from_file = e.what();
    // The file reader names the file by its path, the string parser by "w.csv".
    const auto at = from_file.find(path);
    if (at != std::string::npos) from_file.replace(at, path.size(), "w.csv");
  }
  if (ok_text != ok_file || from_text != from_file)
    fuzz::finding("parse_wind_csv and load_wind_csv disagree",
                  "--- text ---\n" + from_text + "\n--- file ---\n" + from_file);
}

void states(const std::string& text) {
  static const std::string in = fuzz::scratch("s.csv"), out = fuzz::scratch("e.csv");
  if (!fuzz::write_file(in, text)) return;
  dobibs::EvalOptions o;
  o.input = in;
  o.output = out;
  o.format = "csv";
  try {
    dobibs::cmd_eval_controller(o);
  } catch (const ConfigError&) {
    return;
  }
  // Accepted: one output row per data row (lines that are neither blank nor comments, after the
  // header), and the header line first.
  std::istringstream src(text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? text.substr(3) : text);
  long rows = -1;
  for (std::string line; std::getline(src, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!dobibs::csv_skip_line(line)) ++rows;
  }
  std::ifstream res(out);
  long out_rows = -1;
  for (std::string line; std::getline(res, line);) ++out_rows;
  if (rows != out_rows)
    fuzz::finding("eval-controller wrote a different number of rows than it read",
                  std::to_string(rows) + " rows in, " + std::to_string(out_rows) + " out");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  wind(text);
  states(text);
  return 0;
}
