// The run record: one journal entry per finished run (journal.hpp, docs/sweep-directory.md)
// and the runs table (runs.csv, /runs in summary.h5), both laid out from io/record_schema.hpp.
// Private to src/io.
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
/// 16 lowercase hex digits.
std::string hex16(std::uint64_t v);

/// The names of a record entry's fields, in order: index, id, seed, config_hash, status,
/// reason, then t_end, the tabled metric and solver fields and ticks (a session header lists
/// them).
const std::vector<std::string>& field_names();

/// The journal line of a finished run (kind R). The configuration hash and the session's code
/// version name what the run's outputs depend on.
std::string encode(const RunRecord& r, std::uint64_t config_hash);

/// A parsed record, or why the entry is not a valid record of this sweep.
struct Parsed {
  std::optional<RunRecord> record;
  long index = -1;      ///< the run the entry names (-1 when unreadable or out of range)
  std::string problem;  ///< e.g. "made with another configuration"; empty when valid
};
/// Check an R entry's fields (already checksum-verified) against the sweep: every field
/// present and a number where one is due, the index a run of the sweep, its id and seed that
/// run's, the configuration hash run_config_hash(spec, run). The code version is the session's
/// (checked by the caller).
Parsed decode(const std::vector<std::string>& fields, const SweepSpec& spec);

/// A column of the runs table.
struct RunColumn {
  std::string name, unit;
  bool is_string = false;  ///< a string column in summary.h5 (numbers otherwise)
  bool is_count = false;   ///< numbers written as integers in a record
  std::function<std::string(const RunRecord&, const SweepSpec&)> text;  ///< label columns
  std::function<double(const RunRecord&)> number;                       ///< numeric columns
};
/// The labels of a run, then t_end, the tabled metric and solver fields, and the tick count.
/// (The grid-value columns, which depend on the sweep, are inserted after grid_label by the
/// summary writer.)
const std::vector<RunColumn>& run_columns();

}  // namespace dobibs::records
