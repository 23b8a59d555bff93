// HDF5 output of one run: a self-describing trace (layout: docs/hdf5-layout.md).
// Files are written under a temporary name in the target directory and renamed into place, so a
// crash never leaves a half-written file under the final name.
#pragma once

#include <string>
#include <vector>

#include "dobibs/core/scenario.hpp"
#include "dobibs/core/trace.hpp"
#include "dobibs/io/atomic_file.hpp"  // OutputError; the writers below are atomic
#include "dobibs/sim/simulator.hpp"

namespace dobibs {

struct TraceFileInfo {
  std::string config_yaml;   ///< the fully resolved scenario (dump_scenario)
  std::uint64_t seed = 0;
  std::string controller;    ///< display name, e.g. "DOB-IBS"
  std::vector<std::string> controller_state_names;
};

/// Write the trace of one run to `path` (atomically). Throws OutputError.
void write_trace_h5(const std::string& path, const TraceFileInfo& info, const RunResult& result,
                    const std::vector<TraceSample>& samples, bool reference_derivatives);

}  // namespace dobibs

namespace dobibs {

/// A column of a table written to HDF5: numbers (float64) or strings, with units.
struct H5Column {
  std::string name;
  std::string units;              ///< "" for dimensionless or strings
  std::vector<double> numbers;    ///< used when strings is empty
  std::vector<std::string> strings;
  bool is_string = false;
};
/// A group of equally long columns, e.g. /runs or /aggregates.
struct H5Group {
  std::string name;
  std::vector<H5Column> columns;
};

/// Write tables (one dataset per column, under /<group>/<column>) and root string attributes
/// to `path`, atomically. Throws OutputError.
void write_table_h5(const std::string& path, const std::vector<H5Group>& groups,
                    const std::vector<std::pair<std::string, std::string>>& attributes);

}  // namespace dobibs
