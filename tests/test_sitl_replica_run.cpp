// The SITL replica inside the simulator (configs/sitl/*.yaml): off reduces to the paper
// scenario bit for bit; a run is a pure function of its seed; the integrated controller rate.
#include <gtest/gtest.h>

#include <vector>

#include "dobibs/io/config.hpp"
#include "dobibs/sim/simulator.hpp"

using namespace dobibs;

namespace {

const std::string kDir = DOBIBS_SOURCE_DIR;

struct Collect final : SampleSink {
  std::vector<std::vector<double>> rows;
  void on_sample(const TraceSample& s) override {
    std::vector<double> r{s.t};
    r.insert(r.end(), s.state.begin(), s.state.end());
    r.insert(r.end(), s.log.begin(), s.log.end());
    for (int i = 0; i < 4; ++i) r.push_back(s.plant.rotor_command[i]);
    rows.push_back(std::move(r));
  }
};

RunResult run(const Scenario& sc, Collect* c) { return simulate(sc, c); }

}  // namespace

// Every replica element present in the config but the section off: the simulator takes the
// paper scenario's path unchanged — traces (state, log, rotor commands) and metrics identical.
TEST(SitlReplicaRun, OffReducesToThePaperScenarioBitForBit) {
  const std::vector<std::string> short_run = {"duration=6", "metrics.window_start=2"};
  const Scenario paper = load_scenario(kDir + "/configs/paper/scenario.yaml", short_run);
  auto off_set = short_run;
  off_set.push_back("sitl.preset=2019");
  off_set.push_back("sitl.enabled=false");
  const Scenario off = load_scenario(kDir + "/configs/paper/scenario.yaml", off_set);
  ASSERT_FALSE(off.sitl.enabled);
  ASSERT_TRUE(off.sitl.code.enabled);  // the preset was read
  Collect a, b;
  const RunResult ra = run(paper, &a), rb = run(off, &b);
  ASSERT_TRUE(ra.ok());
  EXPECT_EQ(ra.metrics.rmse, rb.metrics.rmse);
  EXPECT_EQ(ra.controller_ticks, rb.controller_ticks);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t i = 0; i < a.rows.size(); ++i) ASSERT_EQ(a.rows[i], b.rows[i]) << "sample " << i;
  // ... and the replica on differs (the test can fail).
  const Scenario on = load_scenario(kDir + "/configs/sitl/2019.yaml", short_run);
  Collect c;
  const RunResult rc = run(on, &c);
  EXPECT_NE(rc.metrics.rmse, ra.metrics.rmse);
}

// Deterministic per seed; another seed gives another flight.
TEST(SitlReplicaRun, DeterministicPerSeed) {
  const std::vector<std::string> set = {"duration=8", "metrics.window_start=2", "seed=7"};
  const Scenario sc = load_scenario(kDir + "/configs/sitl/2019.yaml", set);
  Collect a, b;
  const RunResult ra = run(sc, &a), rb = run(sc, &b);
  ASSERT_TRUE(ra.ok()) << ra.reason;
  EXPECT_EQ(ra.metrics.rmse, rb.metrics.rmse);
  ASSERT_EQ(a.rows, b.rows);
  Scenario other = sc;
  other.seed = 8;
  Collect c;
  const RunResult rc = run(other, &c);
  EXPECT_NE(rc.metrics.rmse, ra.metrics.rmse);
}

// Integrated rates: 4 ms IMU messages wake LPE (10 ms interval) every 12 ms and the controller
// (20 ms interval on LPE) every 24 ms: 10 s -> 10 / 0.024 = 416.7 loops; at sitl.rates: 250hz
// every 4 ms step runs the controller: 2500 loops.
TEST(SitlReplicaRun, ControllerRateInTheLoop) {
  const std::vector<std::string> set = {"duration=10", "metrics.window_start=2"};
  const RunResult r = simulate(load_scenario(kDir + "/configs/sitl/2019.yaml", set));
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_GE(r.controller_ticks, 416);
  EXPECT_LE(r.controller_ticks, 418);
  auto fast = set;
  fast.push_back("sitl.rates=250hz");
  const RunResult f = simulate(load_scenario(kDir + "/configs/sitl/2019.yaml", fast));
  ASSERT_TRUE(f.ok()) << f.reason;
  EXPECT_GE(f.controller_ticks, 2499);
  EXPECT_LE(f.controller_ticks, 2501);
}

// sitl.sim_step_jitter in a full flight: 0 is the preset's flight bit for bit (no draws on the
// step stream); 1 ms changes the flight, deterministically per seed; a latency that could
// reorder steps (sigma >= sim_step / sqrt(6)) is a ConfigError naming the key and the bound.
TEST(SitlReplicaRun, SimStepJitterOption) {
  const std::vector<std::string> base = {"duration=6", "metrics.window_start=2", "seed=3"};
  auto with = [&](const std::string& kv) {
    std::vector<std::string> s = base;
    if (!kv.empty()) s.push_back(kv);
    return load_scenario(kDir + "/configs/sitl/2019.yaml", s);
  };
  Collect preset, zero, j1, j2;
  ASSERT_TRUE(run(with(""), &preset).ok());
  run(with("sitl.sim_step_jitter=0"), &zero);
  EXPECT_EQ(preset.rows, zero.rows);
  // (DOB-IBS, the 2019 file's controller, may be lost at switch-on with jitter: 4/10 in the
  // ablation; the flight up to then is what is compared.)
  const RunResult r1 = run(with("sitl.sim_step_jitter=0.001"), &j1);
  const RunResult r2 = run(with("sitl.sim_step_jitter=0.001"), &j2);
  ASSERT_GT(j1.rows.size(), 10u);
  EXPECT_EQ(r1.reason, r2.reason);
  EXPECT_EQ(j1.rows, j2.rows);
  EXPECT_NE(j1.rows, preset.rows);
  try {
    with("sitl.sim_step_jitter=0.002");
    ADD_FAILURE() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("sitl.sim_step_jitter"), std::string::npos) << m;
    EXPECT_NE(m.find("sqrt(6)"), std::string::npos) << m;
  }
}

// The authors' code as flown wraps a backstepping law: another law with sitl.code on is a
// ConfigError naming controller.type and the way out; with sitl.code off the replica's pipeline
// flies it (SE(3): torque-only, its torque replaces J·ω̇ at the output stage).
TEST(SitlReplicaRun, AuthorsCodeNeedsABacksteppingLaw) {
  const std::vector<std::string> base = {"duration=4", "metrics.window_start=1",
                                         "controller.type=se3"};
  try {
    load_scenario(kDir + "/configs/sitl/2019.yaml", base);
    ADD_FAILURE() << "expected ConfigError";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("controller.type"), std::string::npos) << m;
    EXPECT_NE(m.find("sitl.code.enabled: false"), std::string::npos) << m;
  }
  auto off = base;
  off.push_back("sitl.code.enabled=false");
  const Scenario sc = load_scenario(kDir + "/configs/sitl/2019.yaml", off);
  Collect c;
  const RunResult r = run(sc, &c);
  EXPECT_TRUE(r.ok()) << r.reason;
  EXPECT_LT(r.metrics.rmse, 0.5);
}
