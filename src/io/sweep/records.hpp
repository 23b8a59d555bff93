// The run record: one small text file per finished run (runs/<id>.run) and the runs table
// (runs.csv, /runs in summary.h5), both laid out from io/record_schema.hpp. Private to src/io.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "dobibs/io/sweep.hpp"

namespace dobibs::records {

/// "%.17g": the text reads back to the same double.
std::string fmt17(double v);

/// Where one run's record lives inside an output directory.
std::string record_path(const std::string& dir, const RunSpec& r);
/// Identity of a run's resolved configuration: the dump without the seed, mixed with the seed.
std::uint64_t config_hash(const Scenario& s);

/// The record's text: key/value lines, then "checksum <FNV-1a 64 of every line before it>" and
/// "end". It names what the run's outputs depend on: id, index, seed, the resolved-configuration
/// hash and the code version (version_string()).
std::string serialise(const RunRecord& r, std::uint64_t config_hash);

/// A parsed record, or why the text is not a valid record of this run (then `record` is empty).
struct Parsed {
  std::optional<RunRecord> record;
  std::string problem;  ///< e.g. "checksum mismatch (edited or damaged)"; empty when valid
};
/// Parse and check a record against the run it should describe: complete, checksum, id, index,
/// seed, configuration hash and code version all as expected, every field a number.
Parsed deserialise(const std::string& text, const RunSpec& spec, std::uint64_t config_hash);

/// A column of the runs table.
struct RunColumn {
  std::string name, unit;
  bool is_string = false;  ///< a string column in summary.h5 (numbers otherwise)
  bool is_count = false;   ///< numbers written as integers in a record
  std::function<std::string(const RunRecord&, const SweepSpec&)> text;  ///< label columns
  std::function<double(const RunRecord&)> number;                       ///< numeric columns
};
/// The labels of a run, then t_end, the tabled metric and solver fields, and the tick count.
const std::vector<RunColumn>& run_columns();

}  // namespace dobibs::records
