// Strict loader of a reference path: a CSV file with the header `t,x,y,z` (time [s], position
// north / east / down [m] in N), optionally `yaw` [rad], and optionally all twelve derivative
// columns vx,vy,vz (p' [m/s]), ax,ay,az (p''), jx,jy,jz (p'''), sx,sy,sz (p'''') in any order
// after the position; one row per sample, time strictly increasing. Read through the safe
// input reader (io/input_file.hpp) by the CSV rules of io/csv.hpp; the arrays go to core's
// SampledReference.
#pragma once

#include <cstdint>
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

/// The limit of a reference CSV file (64 MiB, as a wind CSV's).
constexpr std::uintmax_t kMaxReferenceCsvBytes = std::uintmax_t{64} << 20;

/// Parse CSV text (`file` only names it in errors), by the rules of io/csv.hpp: blank lines and
/// lines starting with '#' are skipped, fields may be padded with spaces, a byte-order mark at
/// the start is skipped, a control character is an error; at least two samples; every value
/// finite.
SampledPath parse_reference_csv(const std::string& text, const std::string& file);
/// Read and parse a file through the safe reader (io/input_file.hpp: a regular file of at most
/// kMaxReferenceCsvBytes, noted as an input so that no output of the command replaces it).
SampledPath load_reference_csv(const std::string& path);

}  // namespace dobibs
