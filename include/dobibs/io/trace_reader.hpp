// Reading a trace back (layout: docs/hdf5-layout.md): the states of a run at given times, as
// `dobibs-sim eval-controller --trace` takes them.
#pragma once

#include <string>
#include <vector>

namespace dobibs {

/// The state of a run at requested times: at each time, the last output sample at or before it.
struct TraceStates {
  std::string config_yaml;                ///< the run's resolved scenario (root attribute)
  std::vector<std::string> columns;       ///< t, p_x..p_z, v_x..v_z, q_w..q_z, omega_x..omega_z, then
                                          ///< the controller's state names (delta1_x, ..., u)
  std::vector<std::vector<double>> rows;  ///< one per requested time; t is the sample's time
};

/// Throws ConfigError naming the file for a missing or foreign file, a missing dataset or a
/// time before the first sample or after the last.
TraceStates read_trace_states(const std::string& path, const std::vector<double>& times);

}  // namespace dobibs
