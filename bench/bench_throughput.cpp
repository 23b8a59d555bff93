// Whole-run throughput: simulated seconds per wall second, wall time per simulated second and
// CVODE steps / RHS evaluations per simulated second, for the paper's scenario (60 s, 250 Hz
// sampled DOB-IBS, rotor lag, OU wind, sensor noise, default tolerances) and variants.
// Usage: dobibs_throughput [--repeat N] [--set key=value ...]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "dobibs/io/config.hpp"
#include "dobibs/sim/simulator.hpp"

using namespace dobibs;

namespace {
void measure(const char* label, const Scenario& s, int repeat) {
  double best = 1e300;
  RunResult r;
  for (int i = 0; i < repeat; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    r = simulate(s);
    best = std::min(best,
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  const double T = r.t_end;
  std::printf("| %-34s | %-6s | %8.3f | %9.1f | %10.3f | %9.0f | %9.0f | %8.5f |\n", label,
              to_string(r.status), best, T / best, 1e3 * best / T, r.stats.steps / T,
              r.stats.rhs_evals / T, r.metrics.rmse);
}
}  // namespace

int main(int argc, char** argv) {
  int repeat = 3;
  std::vector<std::string> sets;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc)
      repeat = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--set") && i + 1 < argc)
      sets.push_back(argv[++i]);
  }
  std::printf("best of %d, one thread\n\n", repeat);
  std::printf("| %-34s | %-6s | %8s | %9s | %10s | %9s | %9s | %8s |\n", "case", "status",
              "wall [s]", "sim s/s", "ms wall/s", "steps/s", "RHS/s", "RMSE [m]");
  std::printf(
      "|%s|%s|%s|%s|%s|%s|%s|%s|\n", std::string(36, '-').c_str(), std::string(8, '-').c_str(),
      std::string(10, '-').c_str(), std::string(11, '-').c_str(), std::string(12, '-').c_str(),
      std::string(11, '-').c_str(), std::string(11, '-').c_str(), std::string(10, '-').c_str());
  const Scenario paper = default_scenario(sets);
  measure("paper: DOB-IBS 250 Hz (default)", paper, repeat);
  for (auto [label, extra] : std::vector<std::pair<const char*, std::vector<std::string>>>{
           {"  tight: rtol 1e-6, atol 1e-8",
            {"integrator.rtol=1e-6", "integrator.atol=1e-8", "integrator.atol_rotor=1e-8"}},
           {"  BDF (dense Newton)", {"integrator.method=bdf"}},
           {"  ideal actuators", {"actuator.model=ideal"}},
           {"  50 Hz control", {"controller.rate=50"}},
           {"  continuous control, exact sensors",
            {"controller.mode=continuous", "sensors.position.rate=0", "sensors.position.delay=0",
             "sensors.position.noise_std=[0,0,0]", "sensors.velocity.rate=0",
             "sensors.velocity.delay=0", "sensors.attitude.rate=0",
             "sensors.attitude.noise_std=[0,0,0]", "sensors.body_rate.rate=0",
             "sensors.body_rate.noise_std=[0,0,0]", "wind.model=constant"}}}) {
    std::vector<std::string> all = sets;
    all.insert(all.end(), extra.begin(), extra.end());
    measure(label, default_scenario(all), repeat);
  }
  return 0;
}
