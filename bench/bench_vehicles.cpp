// Micro-benchmarks of vehicles and references: the plant's right-hand side per layout and motor
// model (the hexa's cost against the paper's quad), the allocations, and reference evaluation.
//   build/bench/dobibs_bench_vehicles --benchmark_repetitions=10 --benchmark_report_aggregates_only
#include <benchmark/benchmark.h>

#include <vector>

#include "dobibs/core/allocation.hpp"
#include "dobibs/core/plant.hpp"
#include "dobibs/core/references.hpp"

using namespace dobibs;

namespace {

VehicleModel vehicle(int layout, MotorModel motor) {
  RotorParams r;
  r.max_thrust = 7.75;
  r.torque_ratio = 0.05 / 7.75;
  r.thrust_coefficient = 7.75 / (1000.0 * 1000.0);
  VehicleModel v;
  v.rotors = layout_rotors(static_cast<RotorLayout>(layout), 0.165, r);
  v.motor = motor;
  return v;
}

/// One right-hand side of `plant` at a tilted, moving, spinning state in wind.
void time_derivative(benchmark::State& st, const Plant& plant) {
  std::vector<double> x(static_cast<size_t>(plant.layout().size())), dx(x.size());
  plant.make_state(Vec3(0, 0, -1), Vec3(0.1, 0, 0), Mat3::Identity(), Vec3(0.1, 0, 0),
                   {15.7, Vec3(0.01, 0, 0)}, x);
  for (auto _ : st) {
    plant.derivative(x, {15.7, Vec3(0.01, 0.02, 0.0)}, Vec3(0, -15, 0), dx);
    benchmark::DoNotOptimize(dx.data());
  }
}

}  // namespace

/// Arg 0: layout (0 quad_x, 2 hexa_x, 4 octo_x); arg 1: 0 thrust lag, 1 rotor speed.
static void BM_PlantDerivative(benchmark::State& st) {
  time_derivative(st, Plant(vehicle(static_cast<int>(st.range(0)),
                                    st.range(1) ? MotorModel::kRotorSpeed : MotorModel::kThrustLag),
                            DisturbanceParams{}));
}
BENCHMARK(BM_PlantDerivative)->Args({0, 0})->Args({2, 0})->Args({4, 0})->Args({0, 1})->Args({2, 1});

/// The paper's constructor (VehicleParams, ActuatorParams): the quad path as the simulator uses it.
static void BM_PlantDerivativePaper(benchmark::State& st) {
  time_derivative(st, Plant(VehicleParams{}, ActuatorParams{}, DisturbanceParams{}));
}
BENCHMARK(BM_PlantDerivativePaper);

/// Thrust priority of a saturating demand (the LP path) on hexa_x and octo_x.
static void BM_ThrustPrioritySaturated(benchmark::State& st) {
  const Allocation a(vehicle(static_cast<int>(st.range(0)), MotorModel::kThrustLag).rotors);
  for (auto _ : st) benchmark::DoNotOptimize(a.allocate_thrust_priority(20.0, Vec3(2.0, 1.0, 0.3)));
}
BENCHMARK(BM_ThrustPrioritySaturated)->Arg(2)->Arg(4);

static void BM_MinSnapEvaluate(benchmark::State& st) {
  MinSnapParams p;
  for (int k = 0; k < 20; ++k) p.waypoints.emplace_back(std::sin(k), std::cos(2 * k), -1.0);
  p.speed = 1.0;
  const MinSnap ms(p);
  double t = 0.0;
  const double T = ms.times().back();
  for (auto _ : st) {
    benchmark::DoNotOptimize(ms.evaluate(t));
    t = t + 1e-3 < T ? t + 1e-3 : 0.0;
  }
}
BENCHMARK(BM_MinSnapEvaluate);

BENCHMARK_MAIN();
