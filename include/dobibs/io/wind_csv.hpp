// Strict loader of a wind time series: a CSV file with the header `t,wn,we,wd` (time [s], wind
// velocity north / east / down [m/s]) and one row per sample, time strictly increasing.
#pragma once

#include <string>

#include "dobibs/core/scenario.hpp"
#include "dobibs/io/config.hpp"

namespace dobibs {

/// A malformed wind CSV: "FILE:LINE:COLUMN: expected ..., got '...'" (a ConfigError: exit 2).
class WindCsvError : public ConfigError {
 public:
  WindCsvError(const std::string& file, int line, int column, const std::string& expected,
               const std::string& got);
};

/// Bounds of a wind CSV's values: |t| <= 1e9 s, |wn|, |we|, |wd| <= 1000 m/s.
constexpr double kMaxWindCsvTime = 1e9;
constexpr double kMaxWindCsvSpeed = 1000.0;

/// Parse CSV text (`file` only names it in errors), by the rules of io/csv.hpp: blank lines and
/// lines starting with '#' are skipped, fields may be padded with spaces, a byte-order mark at
/// the start is skipped, a control character is an error. At least one sample; every value
/// finite and within the bounds above; t strictly increasing.
WindSeries parse_wind_csv(const std::string& text, const std::string& file);
/// Read and parse a file through the safe reader (io/input_file.hpp: a regular file of at most
/// kMaxWindCsvBytes, noted as an input so that no output of the command replaces it).
WindSeries load_wind_csv(const std::string& path);

}  // namespace dobibs
