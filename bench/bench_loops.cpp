// What a simulated second costs, per controller and execution mode, against a yardstick loop
// of the same model: the paper's plant (rotor lag, linear drag) in the paper's OU wind, flown by
// a cascaded PD law at 250 Hz (zero-order hold) and integrated by classical RK4 with one step per
// tick, with no sensors, no events other than the ticks and no outputs. The yardstick is the
// cheapest honest simulation of this model, so its CPU time per simulated second travels between
// machines: a controller's cost is quoted as a ratio to it, measured in the same process.
//
//   build/bench/dobibs_bench_loops --benchmark_repetitions=9 \
//       --benchmark_enable_random_interleaving=true --benchmark_format=json > loops.json
//   /usr/bin/python3 bench/loop_ratios.py loops.json
//
// The benchmarks run the full simulate() of the 60-s paper scenario with the controller under
// test and no sink (what a sweep with `traces: none` runs); the SITL case runs
// configs/sitl/2019.yaml (the replica of the authors' pipeline).
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "dobibs/core/plant.hpp"
#include "dobibs/core/random.hpp"
#include "dobibs/core/trajectory.hpp"
#include "dobibs/core/wind.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/sim/simulator.hpp"

using namespace dobibs;

namespace {

constexpr double kDuration = 60.0;  // s, as the paper's scenario

/// The yardstick's law: position PD to a desired force, thrust along it, attitude PD on the
/// small-angle error between body z and the desired thrust direction, yaw held at 0.
ActuatorInput pd_law(const std::vector<double>& x, const ReferenceSample& ref, double m, double g,
                     const Vec3& J) {
  const Vec3 p(x[PlantLayout::kP], x[PlantLayout::kP + 1], x[PlantLayout::kP + 2]);
  const Vec3 v(x[PlantLayout::kV], x[PlantLayout::kV + 1], x[PlantLayout::kV + 2]);
  const Mat3 R = rotation_from_quat(x.data() + PlantLayout::kQ);
  const Vec3 w(x[PlantLayout::kW], x[PlantLayout::kW + 1], x[PlantLayout::kW + 2]);
  // NED: the thrust acts along -b3; F is the force the rotors must produce.
  const Vec3 F = m * (ref.d[2] - 4.0 * (p - ref.d[0]) - 3.0 * (v - ref.d[1])) - m * g * kN3;
  const double T = std::max(0.0, -F.dot(R.col(2)));
  const Vec3 b3_d = -F.normalized();
  const Vec3 e_att = R.transpose() * R.col(2).cross(b3_d);  // axis-angle error in B (small)
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  const Vec3 e(e_att.x(), e_att.y(), -yaw);
  const Vec3 tau =
      J.cwiseProduct(Vec3(60.0, 60.0, 8.0).cwiseProduct(e) - Vec3(12.0, 12.0, 4.0).cwiseProduct(w));
  return {T, tau};
}

void BM_Yardstick(benchmark::State& st) {
  const Scenario sc = default_scenario();
  const Plant plant(sc.vehicle, sc.actuator, sc.disturbance);
  const Figure8 traj{Figure8Params{}};
  const double h = 1.0 / 250.0;
  const int n = plant.layout().size();
  long steps = 0;
  for (auto _ : st) {
    WindProcess wind(sc.wind, derive_seed(sc.seed, "wind"));
    std::vector<double> x(n), k1(n), k2(n), k3(n), k4(n), tmp(n);
    plant.make_state(sc.initial.position, Vec3::Zero(), Mat3::Identity(), Vec3::Zero(),
                     {sc.vehicle.mass * sc.vehicle.gravity, Vec3::Zero()}, x);
    const long ticks = std::lround(kDuration / h);
    for (long k = 0; k < ticks; ++k) {
      const double t = static_cast<double>(k) * h;
      const ActuatorInput u =
          pd_law(x, traj.evaluate(t), sc.vehicle.mass, sc.vehicle.gravity, sc.vehicle.inertia);
      const Vec3 w = wind.current();
      plant.derivative(x, u, w, k1);
      for (int i = 0; i < n; ++i) tmp[i] = x[i] + 0.5 * h * k1[i];
      plant.derivative(tmp, u, w, k2);
      for (int i = 0; i < n; ++i) tmp[i] = x[i] + 0.5 * h * k2[i];
      plant.derivative(tmp, u, w, k3);
      for (int i = 0; i < n; ++i) tmp[i] = x[i] + h * k3[i];
      plant.derivative(tmp, u, w, k4);
      for (int i = 0; i < n; ++i) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
      plant.project(x);
      wind.step();
      ++steps;
    }
    benchmark::DoNotOptimize(x.data());
  }
  st.counters["sim_s"] = kDuration;
  st.counters["steps_per_sim_s"] = static_cast<double>(steps) / (kDuration * st.iterations());
}
BENCHMARK(BM_Yardstick)->Unit(benchmark::kMillisecond);

/// simulate() of one scenario; counters from its solver statistics.
void run_scenario(benchmark::State& st, const Scenario& sc) {
  RunResult r;
  for (auto _ : st) {
    r = simulate(sc);
    benchmark::DoNotOptimize(r.metrics.rmse);
  }
  if (!r.ok())
    st.SkipWithError(("run ended with status " + std::string(to_string(r.status))).c_str());
  st.counters["sim_s"] = r.t_end;
  st.counters["steps_per_sim_s"] = static_cast<double>(r.stats.steps) / r.t_end;
  st.counters["rhs_per_sim_s"] = static_cast<double>(r.stats.rhs_evals) / r.t_end;
}

void BM_Paper(benchmark::State& st, std::vector<std::string> sets) {
  run_scenario(st, default_scenario(sets));
}
BENCHMARK_CAPTURE(BM_Paper, dob_ibs, std::vector<std::string>{})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Paper, bs, std::vector<std::string>{"controller.type=bs"})
    ->Unit(benchmark::kMillisecond);
// SE(3) flies through the thrust-priority allocation, as in configs/paper/table1-baselines.yaml.
BENCHMARK_CAPTURE(BM_Paper, se3,
                  std::vector<std::string>{"controller.type=se3",
                                           "actuator.allocation=thrust_priority"})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Paper, px4, std::vector<std::string>{"controller.type=px4"})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Paper, dob_ibs_continuous,
                  std::vector<std::string>{"controller.mode=continuous"})
    ->Unit(benchmark::kMillisecond);

void BM_SitlReplica(benchmark::State& st) {
  run_scenario(st, load_scenario(std::string(DOBIBS_SOURCE_DIR) + "/configs/sitl/2019.yaml"));
}
BENCHMARK(BM_SitlReplica)->Unit(benchmark::kMillisecond);

}  // namespace
