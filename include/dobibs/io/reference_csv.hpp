// Strict loader of a reference path: a CSV file with the header `t,x,y,z` (time [s], position
// north / east / down [m] in N), optionally `yaw` [rad], and optionally all twelve derivative
// columns vx,vy,vz (p' [m/s]), ax,ay,az (p''), jx,jy,jz (p'''), sx,sy,sz (p'''') in any order
// after the position; one row per sample, time strictly increasing. Read through the checked
// input reader (regular files only, 1 MiB); the arrays go to core's SampledReference.
#pragma once

#include <string>

#include "dobibs/core/references.hpp"
#include "dobibs/io/config.hpp"

namespace dobibs {

/// A malformed reference CSV: "FILE:LINE:COLUMN: reference CSV: expected ..., got '...'"
/// (a ConfigError: exit 2).
class ReferenceCsvError : public ConfigError {
 public:
  ReferenceCsvError(const std::string& file, int line, int column, const std::string& expected,
                    const std::string& got);
};

/// Parse CSV text (`file` only names it in errors). Blank lines and lines starting with '#' are
/// skipped; fields may be padded with spaces; at least two samples; every value finite.
SampledPath parse_reference_csv(const std::string& text, const std::string& file);
/// Read (read_text_file) and parse a file.
SampledPath load_reference_csv(const std::string& path);

}  // namespace dobibs
