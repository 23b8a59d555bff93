// The states eval-controller evaluates a law at (eval_states.hpp).
#include "eval_states.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include "dobibs/core/interrupt.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/csv.hpp"
#include "dobibs/io/trace_reader.hpp"

namespace dobibs {

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

StateSource::StateSource(const std::string& csv)
    : source_(csv),
      csv_(std::make_unique<InputFile>(
          csv, "a CSV file of states (eval-controller --columns lists its columns)",
          kMaxStatesCsvBytes)) {
  std::string line;
  while (csv_->next_line(line, kMaxCsvLine) && csv_skip_line(line)) {
  }
  if (csv_->line_number() == 0 || csv_skip_line(line))
    throw ConfigError(csv +
                      ": file is empty, expected a CSV header (eval-controller --columns "
                      "lists the columns)");
  header_line_ = csv_->line_number();
  check_controls(line, csv_->line_number());
  const CsvLine f = csv_split(line);
  std::map<std::string, int> seen;
  for (const auto& c : f.fields) {
    const std::string where =
        csv + ":" + std::to_string(header_line_) + ":" + std::to_string(c.column);
    if (c.text.empty())
      throw ConfigError(where + ": column " + std::to_string(header_.size() + 1) +
                        " has no name; expected a header of column names");
    if (const std::string shown = visible_text(c.text); shown != c.text)
      throw ConfigError(where + ": column name '" + shown +
                        "' contains an invisible character (shown as \\u{...}); expected a "
                        "plain name such as t or p_x");
    if (const auto it = seen.find(c.text); it != seen.end())
      throw ConfigError(where + ": column '" + visible_text(c.text) +
                        "' appears twice (at columns " + std::to_string(it->second) + " and " +
                        std::to_string(header_.size() + 1) + "); expected each column once");
    seen.emplace(c.text, static_cast<int>(header_.size()) + 1);
    header_.push_back(c.text);
  }
}

StateSource::StateSource(const std::string& trace, const std::vector<double>& times)
    : source_(trace) {
  TraceStates ts = read_trace_states(trace, times);
  header_ = std::move(ts.columns);
  config_yaml_ = std::move(ts.config_yaml);
  trace_rows_ = std::move(ts.rows);
}

void StateSource::for_each(const std::vector<size_t>& needed, const Row& row) {
  if (!csv_) {
    for (const auto& r : trace_rows_) row(r, source_ + " at t = " + fmt(r.front()) + " s");
    return;
  }
  std::vector<double> values(header_.size(), std::numeric_limits<double>::quiet_NaN());
  std::string line;
  while (csv_->next_line(line, kMaxCsvLine)) {
    check_interrupt("reading the states (eval-controller)");
    if (csv_skip_line(line)) continue;
    const long n = csv_->line_number();
    check_controls(line, n);
    const CsvLine f = csv_split(line);
    const std::string where = source_ + ":" + std::to_string(n);
    if (f.fields.size() != header_.size())
      throw ConfigError(where + ": expected " + std::to_string(header_.size()) +
                        " fields (the header's), got " + std::to_string(f.fields.size()));
    for (const size_t i : needed) {
      const std::string& x = f.fields[i].text;
      bool overflow = false;
      const auto v = csv_number(x, &overflow);
      // Overflow (e.g. 1e400) is not the number written: strtod returns +-HUGE_VAL. An
      // explicit inf or nan is taken as written (the law reports it as non-finite input);
      // underflow to a subnormal or zero is the nearest double and accepted.
      if (overflow)
        throw ConfigError(where + ": column '" + header_[i] + "': '" + visible_text(x) +
                          "' is out of range of a double (|x| <= 1.7976931348623157e308)");
      if (!v)
        throw ConfigError(where + ":" + std::to_string(f.fields[i].column) + ": column '" +
                          header_[i] + "': expected a number, got '" + visible_text(x) + "'");
      values[i] = *v;
    }
    row(values, where);
  }
}

void StateSource::rewind() {
  if (!csv_) return;
  first_digest_ = csv_->digest();
  csv_->rewind();
  std::string line;
  while (csv_->line_number() < header_line_ && csv_->next_line(line, kMaxCsvLine)) {
  }
}

void StateSource::check_unchanged() const {
  if (csv_ && csv_->digest() != first_digest_)
    throw ConfigError(source_ + ": the file changed while it was read; run again");
}

void StateSource::check_controls(const std::string& line, long n) const {
  if (const size_t bad = csv_control_character(line); bad != std::string::npos)
    throw ConfigError(source_ + ":" + std::to_string(n) + ":" + std::to_string(bad + 1) +
                      ": expected text fields separated by commas (no control characters), "
                      "got the control character " +
                      csv_control_name(static_cast<unsigned char>(line[bad])));
}

std::vector<double> parse_times(const std::string& text) {
  std::vector<double> out;
  for (const auto& f : csv_split(text).fields) {
    const auto v = csv_number(f.text);
    if (!v || !std::isfinite(*v))
      throw ConfigError("--times: expected comma-separated times in seconds, e.g. 20,30.5; got '" +
                        visible_text(f.text) + "'");
    out.push_back(*v);
  }
  if (out.empty()) throw ConfigError("--times: expected at least one time");
  return out;
}

}  // namespace dobibs
