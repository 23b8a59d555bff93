// HDF5 output of one run: a self-describing trace (layout: docs/hdf5-layout.md).
// Files are written under a temporary name in the target directory and renamed into place, so a
// crash never leaves a half-written file under the final name.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "dobibs/core/scenario.hpp"
#include "dobibs/core/trace.hpp"
#include "dobibs/io/atomic_file.hpp"  // OutputError; the writer below is atomic
#include "dobibs/sim/simulator.hpp"

namespace dobibs {

struct TraceFileInfo {
  std::string config_yaml;  ///< the fully resolved scenario (dump_scenario)
  std::uint64_t seed = 0;
  std::string controller;  ///< display name, e.g. "DOB-IBS"
  std::vector<std::string> controller_state_names;
};

/// The trace of a run as it is recorded: one buffer per dataset of the file (exactly the
/// datasets write_trace_h5 writes, in their row-major layout), reserved for the run's expected
/// number of samples, so recording a sample is a few copies and no allocation.
class TraceBuffer final : public SampleSink {
 public:
  /// For a run of `s`: its output rate and duration, output.reference_derivatives and the
  /// channels its controller logs.
  explicit TraceBuffer(const Scenario& s);
  ~TraceBuffer() override;
  TraceBuffer(const TraceBuffer&) = delete;
  TraceBuffer& operator=(const TraceBuffer&) = delete;

  void on_sample(const TraceSample& s) override;
  std::size_t size() const { return rows_; }

  struct Columns;  // the datasets and their buffers (h5_trace.cpp)
  const Columns& columns() const { return *columns_; }

 private:
  std::unique_ptr<Columns> columns_;
  std::size_t rows_ = 0;
};

/// Write the trace of one run to `path` (atomically). Throws OutputError.
void write_trace_h5(const std::string& path, const TraceFileInfo& info, const RunResult& result,
                    const TraceBuffer& trace);

}  // namespace dobibs
