// Micro-benchmarks of the hot path: the controller evaluation, the plant right-hand side, the
// reference trajectory and one closed-loop derivative.
#include <benchmark/benchmark.h>

#include "dobibs/core/closed_loop.hpp"
#include "dobibs/core/dobibs_controller.hpp"
#include "dobibs/core/plant.hpp"
#include "dobibs/core/trajectory.hpp"
#include "dobibs/core/wind.hpp"

using namespace dobibs;

static void BM_ControllerEvaluate(benchmark::State& st) {
  ControllerParams p;
  p.select(static_cast<ControllerParams::Type>(st.range(0)));
  const auto c = make_controller(p, VehicleParams{});
  const Figure8 traj{Figure8Params{}};
  Measurement m{Vec3(0.6, 0.4, -0.9), Vec3(0.1, -0.2, 0.05),
                rotation_from_euler_zyx(Vec3(0.05, -0.1, 0.2)), Vec3(0.1, 0.2, -0.05)};
  std::vector<double> x(c->state_size(), 0.1), xd(c->state_size());
  x.back() = 15.0;
  const auto ref = traj.evaluate(3.0);
  ControlCommand cmd;
  for (auto _ : st) {
    c->evaluate(3.0, m, ref, x, xd, cmd, nullptr);
    benchmark::DoNotOptimize(cmd);
  }
}
BENCHMARK(BM_ControllerEvaluate)->DenseRange(0, 3)->ArgName("type");

static void BM_PlantDerivativeRotors(benchmark::State& st) {
  const Plant plant(VehicleParams{}, ActuatorParams{}, DisturbanceParams{});
  std::vector<double> x(plant.layout().size()), dx(x.size());
  plant.make_state(Vec3(0, 0, -1), Vec3(0.1, 0, 0), Mat3::Identity(), Vec3(0.1, 0, 0),
                   {15.7, Vec3(0.01, 0, 0)}, x);
  for (auto _ : st) {
    plant.derivative(x, {15.7, Vec3(0.01, 0.02, 0.0)}, Vec3(0, -15, 0), dx);
    benchmark::DoNotOptimize(dx.data());
  }
}
BENCHMARK(BM_PlantDerivativeRotors);

static void BM_Figure8Evaluate(benchmark::State& st) {
  const Figure8 traj{Figure8Params{}};
  double t = 0.0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(traj.evaluate(t));
    t += 1e-3;
  }
}
BENCHMARK(BM_Figure8Evaluate);

static void BM_ClosedLoopDerivative(benchmark::State& st) {
  const Plant plant(VehicleParams{}, ActuatorParams{}, DisturbanceParams{});
  ControllerParams p;
  const auto c = make_controller(p, VehicleParams{});
  const Figure8 traj{Figure8Params{}};
  const ClosedLoop loop{plant, *c, traj, Vec3(0, -15, 0)};
  std::vector<double> y(loop.size(), 0.0), yd(y.size());
  plant.make_state(Vec3(0.5, 0.5, -1), Vec3::Zero(), Mat3::Identity(), Vec3::Zero(),
                   {15.7, Vec3::Zero()}, y);
  y.back() = 15.7;
  for (auto _ : st) {
    loop.derivative(2.0, y, yd);
    benchmark::DoNotOptimize(yd.data());
  }
}
BENCHMARK(BM_ClosedLoopDerivative);

static void BM_WindStep(benchmark::State& st) {
  WindProcess w(WindParams{}, 1);
  for (auto _ : st) {
    w.step();
    benchmark::DoNotOptimize(w.current());
  }
}
BENCHMARK(BM_WindStep);

BENCHMARK_MAIN();
