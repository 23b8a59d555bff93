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

/// Parse CSV text (`file` only names it in errors). Blank lines and lines starting with '#' are
/// skipped; fields may be padded with spaces; at least one sample; every value finite.
WindSeries parse_wind_csv(const std::string& text, const std::string& file);
/// Read and parse a file (a WindCsvError naming it when it cannot be read).
WindSeries load_wind_csv(const std::string& path);

}  // namespace dobibs
