#include <chrono>
#include <cstdio>
#include <iostream>

#include "dobibs/cli/commands.hpp"
#include "dobibs/core/controller.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/h5_trace.hpp"
#include "dobibs/sim/simulator.hpp"

namespace dobibs {

Scenario load_from_options(const ConfigOptions& o) {
  return o.config.empty() ? default_scenario(o.overrides) : load_scenario(o.config, o.overrides);
}

int cmd_validate(const ConfigOptions& o) {
  const Scenario s = load_from_options(o);
  std::printf("%s: ok (%s, %s, %.6g s)\n", o.config.c_str(), s.name.c_str(),
              display_name(s.controller.type), s.duration);
  return 0;
}

int cmd_dump_config(const ConfigOptions& o) {
  std::fputs(dump_scenario(load_from_options(o)).c_str(), stdout);
  return 0;
}

int cmd_run(const RunOptions& o, const std::atomic<bool>* cancel) {
  Scenario s = load_from_options(o);
  if (o.seed) s.seed = *o.seed;
  if (!o.output.empty()) s.output.path = o.output;
  const bool trace = !o.no_trace;
  if (trace) {
    try {
      check_output_path(s.output.path);
    } catch (const OutputError& e) {
      throw ConfigError(std::string("output.path: ") + e.what());
    }
  }
  TraceRecorder recorder;
  const auto t0 = std::chrono::steady_clock::now();
  const RunResult r = simulate(s, trace ? &recorder : nullptr, cancel);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (trace) {
    TraceFileInfo info;
    info.config_yaml = dump_scenario(s);
    info.seed = s.seed;
    info.controller = display_name(s.controller.type);
    info.controller_state_names = make_controller(s.controller, s.vehicle)->state_names();
    write_trace_h5(s.output.path, info, r, recorder.samples, s.output.reference_derivatives);
  }
  if (!o.quiet) {
    std::printf("scenario     %s (%s, %s)\n", s.name.c_str(), display_name(s.controller.type),
                s.controller.mode == ControllerParams::Mode::kSampled ? "sampled" : "continuous");
    std::printf("status       %s%s%s\n", to_string(r.status), r.reason.empty() ? "" : ": ",
                r.reason.c_str());
    std::printf("simulated    %.3f s in %.4f s wall (%.0fx real time)\n", r.t_end, wall,
                wall > 0 ? r.t_end / wall : 0.0);
    std::printf("RMSE |p~|    %.6f m over [%.3g, %.3g] s (%ld samples), max %.4f m\n",
                r.metrics.rmse, s.metrics.window_start, s.metrics.window_end.value_or(s.duration),
                r.metrics.samples, r.metrics.max_error);
    std::printf("solver       %ld steps, %ld RHS evaluations, %ld error-test failures, "
                "%ld restarts\n",
                r.stats.steps, r.stats.rhs_evals, r.stats.error_test_failures, r.stats.restarts);
    if (trace) std::printf("trace        %s\n", s.output.path.c_str());
  }
  if (r.status == RunStatus::kInterrupted) return 130;
  return r.ok() ? 0 : 3;
}

}  // namespace dobibs
