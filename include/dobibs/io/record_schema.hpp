// The fields of a run's outcome, declared once: name, unit, description and how to read and
// write them. The run record (a journal entry), runs.csv, summary.csv, summary.h5 and the root
// attributes of a trace are all written from these tables, so a new metric is one line here.
#pragma once

#include <span>

#include "dobibs/core/metrics.hpp"
#include "dobibs/sim/integrator.hpp"

namespace dobibs {

/// One numeric field of a record of type T.
template <class T>
struct Field {
  enum class Kind { kReal, kCount };
  const char* name;        ///< key in the run record, column in runs.csv and summary.h5
  const char* trace_name;  ///< root attribute of a trace; nullptr: not a scalar attribute there
  const char* unit;        ///< "" for dimensionless
  const char* description;
  Kind kind;
  double (*get)(const T&);
  void (*set)(T&, double);
  /// In the run record and runs.csv. The solver internals that are not (nonlinear iterations,
  /// Jacobian evaluations) reach only the trace: runs.csv is a published column layout.
  bool tabled = true;
};

using MetricField = Field<RunMetrics>;
using SolverField = Field<SolverStats>;

/// The metrics of one run (core/metrics.hpp), in runs.csv order.
std::span<const MetricField> metric_fields();
/// The integrator's counters (sim/integrator.hpp), in runs.csv order; trace names are
/// "solver_<name>".
std::span<const SolverField> solver_fields();

struct Aggregate;
/// Per-(scenario, grid point, controller) aggregates, in summary.csv order (after the labels).
struct AggregateField {
  Field<Aggregate> field;
  /// The metric whose mean over the successful seeds this is; nullptr: computed otherwise.
  const char* mean_of = nullptr;
};
std::span<const AggregateField> aggregate_fields();

/// The field called `name`, or nullptr.
const MetricField* find_metric_field(const char* name);

}  // namespace dobibs
