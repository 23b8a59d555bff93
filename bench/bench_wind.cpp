// Cost of one wind step per model (a turbulence step should cost within 2x of the OU step).
//   build/bench/dobibs_bench_wind --benchmark_repetitions=5 --benchmark_report_aggregates_only
#include <benchmark/benchmark.h>

#include "dobibs/core/wind.hpp"

using namespace dobibs;

static void wind_step(benchmark::State& st, WindParams::Model model) {
  WindParams p;
  p.select(model);
  WindProcess w(p, 1);
  for (auto _ : st) {
    w.step();
    benchmark::DoNotOptimize(w.current());
  }
}
BENCHMARK_CAPTURE(wind_step, ou, WindParams::Model::kOrnsteinUhlenbeck);
BENCHMARK_CAPTURE(wind_step, dryden, WindParams::Model::kDryden);
BENCHMARK_CAPTURE(wind_step, von_karman, WindParams::Model::kVonKarman);
BENCHMARK_CAPTURE(wind_step, gust, WindParams::Model::kGust);

BENCHMARK_MAIN();
