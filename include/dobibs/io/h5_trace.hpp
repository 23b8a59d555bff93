// HDF5 output of one run: a self-describing trace (layout: docs/hdf5-layout.md).
// Files are written under a temporary name in the target directory and renamed into place, so a
// crash never leaves a half-written file under the final name.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <variant>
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
  /// For a run of `s` whose law logs `channels` (a law built outside the registry, e.g. a
  /// ControllerFactory's).
  TraceBuffer(const Scenario& s, std::vector<Channel> channels);
  ~TraceBuffer() override;
  TraceBuffer(const TraceBuffer&) = delete;
  TraceBuffer& operator=(const TraceBuffer&) = delete;

  void on_sample(const TraceSample& s) override;
  std::size_t size() const { return rows_; }

  struct Columns;  // the datasets and their buffers (h5_trace.cpp)
  const Columns& columns() const { return *columns_; }

  /// One dataset of the trace as recorded so far: what write_trace_h5 writes at `path`.
  struct SeriesView {
    std::string_view path;         ///< e.g. "/state/position"
    int cols;                      ///< 0: a 1-D dataset of size() values, else size() x cols
    std::string_view units;        ///< the dataset's `units` attribute
    std::string_view description;  ///< the dataset's `description` attribute
    std::span<const double> data;  ///< size() rows, row-major
  };
  /// The datasets in the order the file holds them.
  std::vector<SeriesView> series() const;

 private:
  std::unique_ptr<Columns> columns_;
  std::size_t rows_ = 0;
};

/// One root attribute of a trace file, with the HDF5 type it is stored as.
struct TraceAttribute {
  using Value = std::variant<std::string, std::int32_t, std::int64_t, std::uint64_t, double,
                             std::vector<double>>;
  std::string name;
  Value value;
};
/// The root attributes of the trace of a run, in the order the file holds them
/// (docs/hdf5-layout.md): format, versions, config, seed, status, solver statistics, metrics.
std::vector<TraceAttribute> trace_root_attributes(const TraceFileInfo& info,
                                                  const RunResult& result);

/// Write the trace of one run to `path` (atomically). Throws OutputError.
void write_trace_h5(const std::string& path, const TraceFileInfo& info, const RunResult& result,
                    const TraceBuffer& trace);

}  // namespace dobibs
