// The work estimate (limits.max_work, io/config.hpp: work_estimate) against measured costs: for
// runs dominated by one kind of event, and mixed ones (the paper's scenario, the SITL replica
// with and without its take-off hover), the estimate W, the solver restarts it predicts and the
// simulator counted, and the CPU time of the run as `dobibs-sim run` does it (trace recorded
// and written). The estimate is honest when CPU time / W is about the same for every kind: the
// table's last column is that ratio over the paper scenario's (median of interleaved rounds).
// The weights in src/io/scenario_checks.cpp come from these per-event costs.
// Usage: dobibs_work_estimate SOURCE_DIR [--rounds N]
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "cpu_time.hpp"
#include "dobibs/core/controller.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/h5_trace.hpp"
#include "dobibs/sim/simulator.hpp"

using namespace dobibs;

namespace {

struct Kind {
  std::string label;
  Scenario s;
  double work = 0.0, restarts = 0.0;
  long measured_restarts = 0;
  std::vector<double> cpu;
};

/// One run as `dobibs-sim run -o` does it; returns its CPU time [s].
double run_once(Kind& k, const std::string& scratch) {
  const double t0 = bench::cpu_seconds();
  TraceBuffer trace(k.s);
  const RunResult r = simulate(k.s, &trace);
  TraceFileInfo info;
  info.config_yaml = dump_scenario(k.s);
  info.seed = k.s.seed;
  info.controller = display_name(k.s.controller.type);
  info.controller_state_names = make_controller(k.s.controller, k.s.vehicle)->state_names();
  write_trace_h5(scratch, info, r, trace);
  k.measured_restarts = r.stats.restarts;
  return bench::cpu_seconds() - t0;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: dobibs_work_estimate SOURCE_DIR [--rounds N]\n");
    return 2;
  }
  const std::string src = argv[1];
  int rounds = 3;
  for (int i = 2; i + 1 < argc; ++i)
    if (!std::strcmp(argv[i], "--rounds")) rounds = std::atoi(argv[i + 1]);
  const std::vector<std::string> quiet_sensors = {
      "sensors.position={noise_std: [0, 0, 0], rate: 0, delay: 0}",
      "sensors.velocity={noise_std: [0, 0, 0], rate: 0, delay: 0}",
      "sensors.attitude={noise_std: [0, 0, 0], rate: 0, delay: 0}",
      "sensors.body_rate={noise_std: [0, 0, 0], rate: 0, delay: 0}"};
  // A 10 s run with almost nothing in it, then one kind of event made dense.
  auto sparse = [&](std::vector<std::string> extra) {
    std::vector<std::string> o = {"duration=10",        "metrics.window_start=1",
                                  "output.rate=1",      "wind.model=constant",
                                  "controller.rate=10", "limits.max_work=1e18"};
    o.insert(o.end(), quiet_sensors.begin(), quiet_sensors.end());
    o.insert(o.end(), extra.begin(), extra.end());
    return default_scenario(o);
  };
  const std::string sitl = src + "/configs/sitl/2019.yaml";
  std::vector<Kind> kinds;
  kinds.push_back({"paper scenario (60 s)", default_scenario()});
  kinds.push_back({"wind steps 5e5 (wind.step 2e-5)", sparse({"wind.model=ou", "wind.step=2e-5"})});
  kinds.push_back({"controller ticks 5e5 (rate 5e4)", sparse({"controller.rate=5e4"})});
  kinds.push_back({"sensor samples 5e5 (rate 5e4)", sparse({"sensors.position.rate=5e4"})});
  kinds.push_back({"output samples 5e5 (rate 5e4)", sparse({"output.rate=5e4"})});
  kinds.push_back({"forced steps 5e5 (max_step 2e-5)", sparse({"integrator.max_step=2e-5"})});
  kinds.push_back({"wind 3.7 ms + 250 Hz ticks (no common grid)",
                   default_scenario({"wind.step=0.0037", "limits.max_work=1e18"})});
  kinds.push_back(
      {"continuous, delayed sensors", default_scenario({"controller.mode=continuous"})});
  kinds.push_back({"SITL replica 2019 (60 s)", load_scenario(sitl)});
  kinds.push_back({"SITL, sim_step 1e-4 s",
                   load_scenario(sitl, {"sitl.sim_step=1e-4", "limits.max_work=1e18"})});
  kinds.push_back(
      {"SITL, estimator every step",
       load_scenario(sitl, {"sitl.sim_step=1e-4", "sitl.lpe_interval=0", "limits.max_work=1e18"})});
  kinds.push_back(
      {"SITL, output clock 1e-4 s",
       load_scenario(sitl, {"sitl.output_clock={mean: 1e-4, spread: 0, quantum: 0, min_period: 0}",
                            "limits.max_work=1e18"})});
  kinds.push_back(
      {"SITL take-off: 120 s hover, 1 s flight",
       load_scenario(sitl, {"sitl.procedure.enabled=true", "sitl.procedure.hover_duration=120",
                            "duration=1", "metrics.window_start=0.5", "limits.max_work=1e18"})});
  for (auto& k : kinds)
    for (const auto& t : work_estimate(k.s)) {
      k.work += t.work();
      k.restarts += t.restarts * t.count;
    }
  const std::string scratch = "/tmp/dobibs_work_estimate." + std::to_string(::getpid()) + ".h5";
  for (int r = 0; r < rounds; ++r)  // interleaved rounds
    for (auto& k : kinds) k.cpu.push_back(run_once(k, scratch));
  std::remove(scratch.c_str());
  const double ref = median(kinds.front().cpu) / kinds.front().work;
  std::printf(
      "median of %d interleaved rounds; CPU time of the run, trace recorded and written\n\n",
      rounds);
  std::printf("| %-44s | %10s | %10s | %10s | %9s | %9s | %6s |\n", "run", "W [units]", "restarts~",
              "restarts", "CPU [s]", "ns / unit", "ratio");
  std::printf("|%s|%s|%s|%s|%s|%s|%s|\n", std::string(46, '-').c_str(),
              std::string(12, '-').c_str(), std::string(12, '-').c_str(),
              std::string(12, '-').c_str(), std::string(11, '-').c_str(),
              std::string(11, '-').c_str(), std::string(8, '-').c_str());
  for (const auto& k : kinds) {
    const double cpu = median(k.cpu);
    std::printf("| %-44s | %10.3g | %10.0f | %10ld | %9.3f | %9.1f | %6.2f |\n", k.label.c_str(),
                k.work, k.restarts, k.measured_restarts, cpu, 1e9 * cpu / k.work,
                cpu / k.work / ref);
  }
  return 0;
}
