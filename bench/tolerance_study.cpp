// Integrator convergence and cost study (docs/integrator-study.md), all in one process:
//  1. the paper scenario (configs/paper/dob_ibs.yaml, DOB-IBS sampled at 250 Hz) and
//  2. its continuous-control variant (configs/paper/dob_ibs_continuous.yaml),
//     each with every integrator method over a range of tolerances, against a reference run with
//     BDF at rtol = atol = 1e-11: max over the output samples of |p - p_ref|, |RMSE - RMSE_ref|,
//     CPU and wall ms per simulated second, steps and RHS evaluations per simulated second;
//  3. the Table 1 sweep (configs/paper/table1.yaml, 80 runs, serial) with each method at its
//     default tolerances: mean RMSE per controller and total CPU seconds.
// CPU time is the thread's own (the machine is shared, so wall time is noisy); with --repeat N
// every configuration runs N times, interleaved, and the minimum is kept.
// Usage: dobibs_tolerance_study [--duration S] [--repeat N] [--no-sweep] [--only
// paper|continuous|sweep]
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "cpu_time.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/sweep.hpp"
#include "dobibs/sim/simulator.hpp"

using namespace dobibs;

namespace {
double cpu_now() { return bench::cpu_seconds(CLOCK_THREAD_CPUTIME_ID); }

struct Out {
  RunResult r;
  std::vector<Vec3> p;
  double wall = 1e300, cpu = 1e300;
};

Out run(const Scenario& s, int repeat) {
  Out o;
  for (int i = 0; i < repeat; ++i) {
    TraceRecorder rec;
    const auto w0 = std::chrono::steady_clock::now();
    const double c0 = cpu_now();
    o.r = simulate(s, &rec);
    o.cpu = std::min(o.cpu, cpu_now() - c0);
    o.wall = std::min(o.wall,
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count());
    o.p.clear();
    for (const auto& x : rec.samples) o.p.push_back(x.p);
  }
  return o;
}

struct Setting {
  const char* method;
  double rtol, atol, atol_rotor;
};

std::vector<std::string> setting_overrides(const Setting& s) {
  if (s.rtol == 0) return {std::string("integrator.method=") + s.method};
  char a[64], b[64], c[64];
  std::snprintf(a, sizeof a, "integrator.rtol=%g", s.rtol);
  std::snprintf(b, sizeof b, "integrator.atol=%g", s.atol);
  std::snprintf(c, sizeof c, "integrator.atol_rotor=%g", s.atol_rotor);
  return {std::string("integrator.method=") + s.method, a, b, c};
}

void study(const char* title, const std::string& file, const std::vector<std::string>& base,
           int repeat) {
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> all = base;
    all.insert(all.end(), extra.begin(), extra.end());
    return load_scenario(file, all);
  };
  const Out ref = run(with(setting_overrides({"bdf", 1e-11, 1e-11, 1e-11})), 1);
  std::printf("\n### %s (%s)\n\nreference: BDF rtol = atol = 1e-11, RMSE %.10f m, %ld steps\n\n",
              title, file.c_str(), ref.r.metrics.rmse, ref.r.stats.steps);
  std::printf(
      "| method | rtol | atol | atol_rotor | max ‖p − p_ref‖ [m] | RMSE − RMSE_ref (abs.) [m] | ms "
      "CPU / sim s | ms wall / sim s | steps / sim s | RHS / sim s | err. test fails / sim s |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  const std::vector<Setting> settings = {
      {"adams", 1e-4, 1e-6, 1e-4},
      {"adams", 1e-6, 1e-8, 1e-8},
      {"bdf", 1e-4, 1e-6, 1e-4},
      {"bdf", 1e-6, 1e-8, 1e-8},
      {"dp54", 1e-3, 1e-5, 1e-3},
      {"dp54", 1e-4, 1e-6, 1e-4},
      {"dp54", 1e-5, 1e-7, 1e-5},
      {"dp54", 1e-6, 1e-8, 1e-6},
      {"dp54", 1e-8, 1e-10, 1e-8},
      {"bs32", 1e-3, 1e-5, 1e-3},
      {"bs32", 1e-4, 1e-6, 1e-4},
      {"bs32", 1e-5, 1e-7, 1e-5},
      {"bs32", 1e-6, 1e-8, 1e-6},
      {"rk4", 0, 0, 0}};  // fixed step (one per stop interval), no tolerances
  // Interleave the repeats: every setting once, then again, so that load changes on the shared
  // machine spread over all rows.
  std::vector<Out> outs(settings.size());
  for (int rep = 0; rep < repeat; ++rep)
    for (size_t i = 0; i < settings.size(); ++i) {
      Out o = run(with(setting_overrides(settings[i])), 1);
      o.cpu = std::min(o.cpu, outs[i].cpu);
      o.wall = std::min(o.wall, outs[i].wall);
      outs[i] = std::move(o);
    }
  for (size_t i = 0; i < settings.size(); ++i) {
    const auto& s = settings[i];
    const auto& o = outs[i];
    double dev = 0;
    for (size_t k = 0; k < o.p.size() && k < ref.p.size(); ++k)
      dev = std::max(dev, (o.p[k] - ref.p[k]).norm());
    if (o.p.size() != ref.p.size() || !o.r.ok()) dev = INFINITY;
    const double T = o.r.t_end;
    char tol[96] = "– | – | –";
    if (s.rtol != 0) std::snprintf(tol, sizeof tol, "%g | %g | %g", s.rtol, s.atol, s.atol_rotor);
    std::printf("| %s | %s | %.2e | %.2e | %.3f | %.3f | %.0f | %.0f | %.1f |\n", s.method, tol,
                dev, std::abs(o.r.metrics.rmse - ref.r.metrics.rmse), 1e3 * o.cpu / T,
                1e3 * o.wall / T, o.r.stats.steps / T, o.r.stats.rhs_evals / T,
                o.r.stats.error_test_failures / T);
  }
}

void sweep(const std::string& file, const std::vector<std::string>& base) {
  std::printf("\n### Table 1 sweep (%s), serial, each method at the default tolerances\n\n",
              file.c_str());
  std::printf(
      "| method | BS | DOB-BS | IBS | DOB-IBS | CPU s (80 runs) |\n|---|---|---|---|---|---|\n");
  for (const char* m : {"adams", "dp54", "bs32", "rk4"}) {
    std::vector<std::string> ov = base;
    ov.push_back(std::string("integrator.method=") + m);
    const SweepSpec spec = load_sweep(file, ov);
    std::map<ControllerParams::Type, std::pair<double, int>> acc;
    const double c0 = cpu_now();
    for (const RunSpec& r : expand(spec)) {
      const RunResult res = simulate(resolve_run(spec, r));
      auto& a = acc[spec.controllers[r.controller_index].type];
      a.first += res.metrics.rmse;
      a.second += 1;
    }
    const double cpu = cpu_now() - c0;
    std::printf("| %s |", m);
    for (auto t : {ControllerParams::Type::kBS, ControllerParams::Type::kDobBS,
                   ControllerParams::Type::kIBS, ControllerParams::Type::kDobIBS})
      std::printf(" %.6f |", acc[t].first / acc[t].second);
    std::printf(" %.2f |\n", cpu);
    std::fflush(stdout);
  }
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> base;
  int repeat = 1;
  bool do_sweep = true;
  std::string only;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--duration") && i + 1 < argc) {
      const double d = std::atof(argv[++i]);
      base.push_back("duration=" + std::to_string(d));
      base.push_back("metrics.window_start=" + std::to_string(d / 3));
    } else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--no-sweep")) {
      do_sweep = false;
    } else if (!std::strcmp(argv[i], "--only") && i + 1 < argc) {
      only = argv[++i];
    }
  }
  if (only.empty() || only == "paper")
    study("Paper scenario, sampled DOB-IBS", "configs/paper/dob_ibs.yaml", base, repeat);
  if (only.empty() || only == "continuous")
    study("Continuous-control DOB-IBS", "configs/paper/dob_ibs_continuous.yaml", base, repeat);
  if (do_sweep) sweep("configs/paper/table1.yaml", {});
  return 0;
}
