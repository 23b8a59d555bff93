// The states eval-controller evaluates a law at: a CSV file of states or a trace's samples at
// given times. Private to the CLI (eval_controller.cpp).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "dobibs/io/input_file.hpp"

namespace dobibs {

/// A double as "%.17g" (reads back to the same double).
std::string fmt(double v);

/// Where the states come from: a CSV file read row by row (twice: every row is checked before
/// anything is written, so a bad row leaves no partial output), or a trace's samples at the
/// given times. A row is a number per header column (only the columns the law reads are parsed;
/// the others are NaN).
class StateSource {
 public:
  /// The CSV file: its header is read and checked (no duplicate or unnamed columns).
  explicit StateSource(const std::string& csv);
  /// A trace's samples at the given times (a few rows, already numbers).
  StateSource(const std::string& trace, const std::vector<double>& times);

  const std::string& source() const { return source_; }
  const std::vector<std::string>& header() const { return header_; }
  const std::string& config_yaml() const { return config_yaml_; }  ///< a trace's own scenario
  bool from_csv() const { return csv_ != nullptr; }
  /// Where the header is, for messages ("file:LINE" of a CSV; the trace's name).
  std::string header_where() const {
    return csv_ ? source_ + ":" + std::to_string(header_line_) : source_;
  }

  using Row = std::function<void(const std::vector<double>& values, const std::string& where)>;
  /// Calls row(values, where) for every row; for a CSV `needed` are the columns parsed.
  void for_each(const std::vector<size_t>& needed, const Row& row);

  /// Back to the first row, for the second pass over a CSV; the pass must read what the first
  /// read (a file edited meanwhile would make the output a mix of two inputs).
  void rewind();
  void check_unchanged() const;

 private:
  void check_controls(const std::string& line, long n) const;

  std::string source_;
  std::unique_ptr<InputFile> csv_;
  long header_line_ = 0;
  std::uint64_t first_digest_ = 0;
  std::vector<std::string> header_;
  std::string config_yaml_;
  std::vector<std::vector<double>> trace_rows_;
};

/// --times: comma-separated finite times [s].
std::vector<double> parse_times(const std::string& text);

}  // namespace dobibs
