// JSON output through nlohmann-json (Debian: nlohmann-json3-dev) instead of hand-formatted
// text: keys keep their insertion order, strings are escaped, non-finite numbers become null.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "dobibs/core/metrics.hpp"
#include "dobibs/sim/integrator.hpp"

namespace dobibs {

using Json = nlohmann::ordered_json;

/// Indented text with a final newline (the form written to files).
std::string json_text(const Json& j);
/// Write json_text(j) to `path` atomically (io/atomic_file). Throws OutputError.
void write_json_file(const std::string& path, const Json& j);

/// A run's metrics and solver counters as an object, keyed and ordered by io/record_schema.hpp
/// (every field, including the trace-only solver counters).
Json run_outcome_json(const RunMetrics& m, const SolverStats& s);

}  // namespace dobibs
