// Reading a trace back (layout: docs/hdf5-layout.md): the states of a run at given times, as
// `dobibs-sim eval-controller --trace` takes them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace dobibs {

/// The state of a run at requested times: at each time, the last output sample at or before it.
struct TraceStates {
  std::string config_yaml;           ///< the run's resolved scenario (root attribute)
  std::vector<std::string> columns;  ///< t, p_x..p_z, v_x..v_z, q_w..q_z, omega_x..omega_z, then
                                     ///< the controller's state names (delta1_x, ..., u)
  std::vector<std::vector<double>> rows;  ///< one per requested time; t is the sample's time
};

/// Throws ConfigError naming the file for a missing or foreign file, a missing dataset or a
/// time before the first sample or after the last.
TraceStates read_trace_states(const std::string& path, const std::vector<double>& times);

}  // namespace dobibs

namespace dobibs {

/// What a sweep's run record says its trace must hold (the resume and merge check).
struct TraceExpectation {
  std::string config_yaml;  ///< dump_scenario() of the run's resolved scenario
  std::uint64_t seed = 0;
  std::string status;
  double t_end = 0.0;
};

/// Why the trace at `path` is not the one the record describes: missing, not HDF5, truncated or
/// damaged (HDF5 cannot open or read it), another format, configuration, seed, status or t_end,
/// or no samples. Empty when it matches. Never throws.
std::string trace_mismatch(const std::string& path, const TraceExpectation& want);

}  // namespace dobibs
