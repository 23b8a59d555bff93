#include "dobibs/io/record_schema.hpp"

#include <cstring>

#include "dobibs/io/sweep.hpp"

namespace dobibs {

namespace {

using MK = MetricField::Kind;
using SK = SolverField::Kind;
using AK = Field<Aggregate>::Kind;

// clang-format off
const MetricField kMetricFields[] = {
    {"rmse", "rmse", "m", "RMSE of ||p - p_d|| over the metrics window", MK::kReal,
     [](const RunMetrics& m) { return m.rmse; }, [](RunMetrics& m, double v) { m.rmse = v; }},
    // The per-axis RMSEs are one 3-vector attribute, rmse_axis, in a trace.
    {"rmse_x", nullptr, "m", "RMSE of the x position error", MK::kReal,
     [](const RunMetrics& m) { return m.rmse_axis.x(); }, [](RunMetrics& m, double v) { m.rmse_axis.x() = v; }},
    {"rmse_y", nullptr, "m", "RMSE of the y position error", MK::kReal,
     [](const RunMetrics& m) { return m.rmse_axis.y(); }, [](RunMetrics& m, double v) { m.rmse_axis.y() = v; }},
    {"rmse_z", nullptr, "m", "RMSE of the z position error", MK::kReal,
     [](const RunMetrics& m) { return m.rmse_axis.z(); }, [](RunMetrics& m, double v) { m.rmse_axis.z() = v; }},
    {"max_error", "max_error", "m", "largest ||p - p_d|| in the window", MK::kReal,
     [](const RunMetrics& m) { return m.max_error; }, [](RunMetrics& m, double v) { m.max_error = v; }},
    {"thrust_rms", "thrust_rms", "N", "RMS of the total thrust u in the window", MK::kReal,
     [](const RunMetrics& m) { return m.thrust_rms; }, [](RunMetrics& m, double v) { m.thrust_rms = v; }},
    {"torque_rms", "torque_rms", "N m", "RMS of ||tau|| in the window", MK::kReal,
     [](const RunMetrics& m) { return m.torque_rms; }, [](RunMetrics& m, double v) { m.torque_rms = v; }},
    {"saturation_fraction", "saturation_fraction", "", "share of window samples with a rotor at 0 or T_max", MK::kReal,
     [](const RunMetrics& m) { return m.saturation_fraction; }, [](RunMetrics& m, double v) { m.saturation_fraction = v; }},
    {"samples", "metric_samples", "", "samples in the metrics window", MK::kCount,
     [](const RunMetrics& m) { return static_cast<double>(m.samples); }, [](RunMetrics& m, double v) { m.samples = static_cast<long>(v); }},
};

const SolverField kSolverFields[] = {
    {"steps", "solver_steps", "", "CVODE internal steps", SK::kCount,
     [](const SolverStats& s) { return static_cast<double>(s.steps); }, [](SolverStats& s, double v) { s.steps = static_cast<long>(v); }},
    {"rhs_evals", "solver_rhs_evals", "", "right-hand side evaluations", SK::kCount,
     [](const SolverStats& s) { return static_cast<double>(s.rhs_evals); }, [](SolverStats& s, double v) { s.rhs_evals = static_cast<long>(v); }},
    {"error_test_failures", "solver_error_test_failures", "", "local error test failures", SK::kCount,
     [](const SolverStats& s) { return static_cast<double>(s.error_test_failures); }, [](SolverStats& s, double v) { s.error_test_failures = static_cast<long>(v); }},
    {"nonlinear_convergence_failures", "solver_nonlinear_convergence_failures", "", "nonlinear solver convergence failures", SK::kCount,
     [](const SolverStats& s) { return static_cast<double>(s.nonlinear_convergence_failures); }, [](SolverStats& s, double v) { s.nonlinear_convergence_failures = static_cast<long>(v); }},
    {"nonlinear_iterations", "solver_nonlinear_iterations", "", "nonlinear solver iterations", SK::kCount,
     [](const SolverStats& s) { return static_cast<double>(s.nonlinear_iterations); }, [](SolverStats& s, double v) { s.nonlinear_iterations = static_cast<long>(v); }, false},
    {"jacobian_evals", "solver_jacobian_evals", "", "Jacobian evaluations", SK::kCount,
     [](const SolverStats& s) { return static_cast<double>(s.jacobian_evals); }, [](SolverStats& s, double v) { s.jacobian_evals = static_cast<long>(v); }, false},
    {"restarts", "solver_restarts", "", "integrator restarts at discontinuities", SK::kCount,
     [](const SolverStats& s) { return static_cast<double>(s.restarts); }, [](SolverStats& s, double v) { s.restarts = static_cast<long>(v); }},
};

const AggregateField kAggregateFields[] = {
    {{"n", nullptr, "", "successful runs (finite RMSE)", AK::kCount,
      [](const Aggregate& a) { return static_cast<double>(a.n); }, [](Aggregate& a, double v) { a.n = static_cast<long>(v); }}},
    {{"failed", nullptr, "", "failed or non-finite runs", AK::kCount,
      [](const Aggregate& a) { return static_cast<double>(a.failed); }, [](Aggregate& a, double v) { a.failed = static_cast<long>(v); }}},
    {{"rmse_mean", nullptr, "m", "mean RMSE over the successful seeds", AK::kReal,
      [](const Aggregate& a) { return a.mean; }, [](Aggregate& a, double v) { a.mean = v; }}, "rmse"},
    {{"rmse_std", nullptr, "m", "sample standard deviation of the RMSE", AK::kReal,
      [](const Aggregate& a) { return a.stddev; }, [](Aggregate& a, double v) { a.stddev = v; }}},
    {{"rmse_ci95", nullptr, "m", "95% confidence half-width of the mean RMSE (Student t)", AK::kReal,
      [](const Aggregate& a) { return a.ci95; }, [](Aggregate& a, double v) { a.ci95 = v; }}},
    {{"max_error_mean", nullptr, "m", "mean of max_error", AK::kReal,
      [](const Aggregate& a) { return a.max_error_mean; }, [](Aggregate& a, double v) { a.max_error_mean = v; }}, "max_error"},
    {{"saturation_mean", nullptr, "", "mean of saturation_fraction", AK::kReal,
      [](const Aggregate& a) { return a.saturation_mean; }, [](Aggregate& a, double v) { a.saturation_mean = v; }}, "saturation_fraction"},
    {{"thrust_rms_mean", nullptr, "N", "mean of thrust_rms", AK::kReal,
      [](const Aggregate& a) { return a.thrust_rms_mean; }, [](Aggregate& a, double v) { a.thrust_rms_mean = v; }}, "thrust_rms"},
    {{"torque_rms_mean", nullptr, "N m", "mean of torque_rms", AK::kReal,
      [](const Aggregate& a) { return a.torque_rms_mean; }, [](Aggregate& a, double v) { a.torque_rms_mean = v; }}, "torque_rms"},
    // Paired differences of the RMSE (this group minus a reference, same seed index).
    {{"ref_pairs", nullptr, "", "seed indices where this and the reference controller both succeeded", AK::kCount,
      [](const Aggregate& a) { return static_cast<double>(a.ref_pairs); }, [](Aggregate& a, double v) { a.ref_pairs = static_cast<long>(v); }}},
    {{"ref_diff_mean", nullptr, "m", "mean paired RMSE difference, this minus the reference controller", AK::kReal,
      [](const Aggregate& a) { return a.ref_diff_mean; }, [](Aggregate& a, double v) { a.ref_diff_mean = v; }}},
    {{"ref_diff_ci95", nullptr, "m", "95% confidence half-width of ref_diff_mean (Student t)", AK::kReal,
      [](const Aggregate& a) { return a.ref_diff_ci95; }, [](Aggregate& a, double v) { a.ref_diff_ci95 = v; }}},
    {{"ref_diff_p", nullptr, "", "paired t-test p-value (two-sided) against the reference controller", AK::kReal,
      [](const Aggregate& a) { return a.ref_diff_p; }, [](Aggregate& a, double v) { a.ref_diff_p = v; }}},
    {{"ref_diff_p_holm", nullptr, "", "ref_diff_p adjusted by Holm's step-down method over every controller comparison of the summary", AK::kReal,
      [](const Aggregate& a) { return a.ref_diff_p_holm; }, [](Aggregate& a, double v) { a.ref_diff_p_holm = v; }}},
    {{"grid_pairs", nullptr, "", "seed indices where this and the reference grid point both succeeded", AK::kCount,
      [](const Aggregate& a) { return static_cast<double>(a.grid_pairs); }, [](Aggregate& a, double v) { a.grid_pairs = static_cast<long>(v); }}},
    {{"grid_diff_mean", nullptr, "m", "mean paired RMSE difference, this minus the reference grid point", AK::kReal,
      [](const Aggregate& a) { return a.grid_diff_mean; }, [](Aggregate& a, double v) { a.grid_diff_mean = v; }}},
    {{"grid_diff_ci95", nullptr, "m", "95% confidence half-width of grid_diff_mean (Student t)", AK::kReal,
      [](const Aggregate& a) { return a.grid_diff_ci95; }, [](Aggregate& a, double v) { a.grid_diff_ci95 = v; }}},
    {{"grid_diff_p", nullptr, "", "paired t-test p-value (two-sided) against the reference grid point", AK::kReal,
      [](const Aggregate& a) { return a.grid_diff_p; }, [](Aggregate& a, double v) { a.grid_diff_p = v; }}},
    {{"grid_diff_p_holm", nullptr, "", "grid_diff_p adjusted by Holm's step-down method over every grid-point comparison of the summary", AK::kReal,
      [](const Aggregate& a) { return a.grid_diff_p_holm; }, [](Aggregate& a, double v) { a.grid_diff_p_holm = v; }}},
};
// clang-format on

}  // namespace

std::span<const MetricField> metric_fields() { return kMetricFields; }
std::span<const SolverField> solver_fields() { return kSolverFields; }
std::span<const AggregateField> aggregate_fields() { return kAggregateFields; }

const MetricField* find_metric_field(const char* name) {
  for (const auto& f : kMetricFields)
    if (std::strcmp(f.name, name) == 0) return &f;
  return nullptr;
}

}  // namespace dobibs
