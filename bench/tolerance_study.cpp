// Integrator convergence study (docs/integrator-study.md): the paper scenario at a range of
// CVODE methods and tolerances, against a reference at rtol = atol = 1e-11. Reports the
// deviation of the trajectory (max over output samples of |p - p_ref|), the relative RMSE error,
// the cost (wall ms per simulated second, steps and RHS evaluations per simulated second).
// Usage: dobibs_tolerance_study [--duration S] [--set key=value ...]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "dobibs/io/config.hpp"
#include "dobibs/sim/simulator.hpp"

using namespace dobibs;

namespace {
struct Out {
  RunResult r;
  std::vector<Vec3> p;
  double wall = 0;
};
Out run(const Scenario& s) {
  Out o;
  TraceRecorder rec;
  const auto t0 = std::chrono::steady_clock::now();
  o.r = simulate(s, &rec);
  o.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const auto& x : rec.samples) o.p.push_back(x.p);
  return o;
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> sets;
  double duration = 60;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--set") && i + 1 < argc) sets.push_back(argv[++i]);
    if (!std::strcmp(argv[i], "--duration") && i + 1 < argc) duration = std::atof(argv[++i]);
  }
  sets.push_back("duration=" + std::to_string(duration));
  sets.push_back("metrics.window_start=" + std::to_string(duration / 3));
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> all = sets;
    all.insert(all.end(), extra.begin(), extra.end());
    return default_scenario(all);
  };
  const Out ref = run(with({"integrator.method=bdf", "integrator.rtol=1e-11", "integrator.atol=1e-11",
                            "integrator.atol_rotor=1e-11"}));
  std::printf("reference: BDF rtol = atol = 1e-11, RMSE %.10f m, %ld steps\n\n", ref.r.metrics.rmse,
              ref.r.stats.steps);
  std::printf("| method | rtol | atol | atol_rotor | max ‖p − p_ref‖ [m] | rel. RMSE error | ms wall / sim s | steps / sim s | RHS / sim s |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  const char* methods[] = {"adams", "bdf"};
  const double tols[][3] = {{1e-3, 1e-5, 1e-3}, {1e-4, 1e-6, 1e-4}, {1e-4, 1e-6, 1e-3},
                            {1e-5, 1e-7, 1e-5}, {1e-6, 1e-8, 1e-8}, {1e-8, 1e-10, 1e-10}};
  for (const char* m : methods)
    for (const auto& t : tols) {
      char a[64], b[64], c[64];
      std::snprintf(a, sizeof a, "integrator.rtol=%g", t[0]);
      std::snprintf(b, sizeof b, "integrator.atol=%g", t[1]);
      std::snprintf(c, sizeof c, "integrator.atol_rotor=%g", t[2]);
      const Out o = run(with({std::string("integrator.method=") + m, a, b, c}));
      double dev = 0;
      for (size_t i = 0; i < o.p.size() && i < ref.p.size(); ++i) dev = std::max(dev, (o.p[i] - ref.p[i]).norm());
      const double T = o.r.t_end;
      std::printf("| %s | %g | %g | %g | %.2e | %.2e | %.3f | %.0f | %.0f |\n", m, t[0], t[1], t[2],
                  dev, std::abs(o.r.metrics.rmse - ref.r.metrics.rmse) / ref.r.metrics.rmse,
                  1e3 * o.wall / T, o.r.stats.steps / T, o.r.stats.rhs_evals / T);
    }
  return 0;
}
