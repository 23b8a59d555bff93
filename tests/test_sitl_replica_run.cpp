// The SITL replica inside the simulator (configs/sitl/*.yaml): off reduces to the paper
// scenario bit for bit; a run is a pure function of its seed; the integrated controller rate.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "dobibs/io/config.hpp"
#include "dobibs/sim/control_loop.hpp"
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

namespace {

/// The samples' truth, what the law was fed and the loop's channels, by name.
struct Seen final : SampleSink {
  std::vector<double> t;
  std::vector<Vec3> p, p_hat, e_est, e_truth;
  std::vector<double> gps_age, gps_state_age;
  std::size_t loop_size = 0;
  bool wants_controller_log() const override { return false; }
  void on_sample(const TraceSample& s) override {
    t.push_back(s.t);
    p.push_back(s.p);
    p_hat.push_back(Vec3(s.loop_log[0], s.loop_log[1], s.loop_log[2]));
    e_est.push_back(s.estimate_error);
    e_truth.push_back(s.p - s.ref.d[0]);
    loop_size = s.loop_log.size();
    gps_age.push_back(s.loop_log[loop_size - 2]);
    gps_state_age.push_back(s.loop_log[loop_size - 1]);
  }
  /// The shift (output samples) minimising the RMS of p^(t) - p(t - shift) over t >= t0.
  int best_lag(double t0, int max_shift) const {
    int best = 0;
    double best_rms = 1e300;
    for (int k = 0; k <= max_shift; ++k) {
      double se = 0.0;
      int n = 0;
      for (std::size_t i = static_cast<std::size_t>(k); i < t.size(); ++i)
        if (t[i] >= t0) {
          se += (p_hat[i] - p[i - static_cast<std::size_t>(k)]).squaredNorm();
          ++n;
        }
      if (n > 0 && se / n < best_rms) {
        best_rms = se / n;
        best = k;
      }
    }
    return best;
  }
};

}  // namespace

// The loop's channels are what the law was fed: seen_position is LPE's p^ and the estimate
// error p^ - p_d; metrics.error: estimate is the RMSE of that error, truth the RMSE of p - p_d,
// both over the same samples of the same flight (the flight itself is identical bit for bit).
TEST(SitlReplicaRun, EstimateMetricIsWhatTheLawWasFed) {
  const std::vector<std::string> set = {"duration=30", "metrics.window_start=20"};
  const Scenario truth = load_scenario(kDir + "/configs/sitl/2019.yaml", set);
  auto est_set = set;
  est_set.push_back("metrics.error=estimate");
  const Scenario est = load_scenario(kDir + "/configs/sitl/2019.yaml", est_set);
  Seen a, b;
  const RunResult ra = simulate(truth, &a), rb = simulate(est, &b);
  ASSERT_TRUE(ra.ok()) << ra.reason;
  ASSERT_TRUE(rb.ok()) << rb.reason;
  EXPECT_EQ(a.p, b.p);  // the metric does not change the flight
  std::size_t declared = 0;
  for (const Channel& c : loop_channels(truth)) declared += static_cast<std::size_t>(c.size);
  EXPECT_EQ(a.loop_size, declared);
  EXPECT_EQ(declared, 44u);
  // rmse is the chosen error's; both are reported either way.
  EXPECT_EQ(ra.metrics.rmse, ra.metrics.rmse_truth);
  EXPECT_EQ(rb.metrics.rmse, rb.metrics.rmse_estimate);
  EXPECT_EQ(ra.metrics.rmse_estimate, rb.metrics.rmse_estimate);
  EXPECT_EQ(ra.metrics.rmse_truth, rb.metrics.rmse_truth);
  // Recomputed from the samples: the estimate error at each sample is finite after the first
  // loop and the RMSE over [20, 30] s matches.
  double se = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < a.t.size(); ++i)
    if (a.t[i] >= 20.0 - 1e-9) {
      ASSERT_TRUE(a.e_est[i].allFinite()) << a.t[i];
      se += a.e_est[i].squaredNorm();
      ++n;
    }
  EXPECT_NEAR(std::sqrt(se / n), ra.metrics.rmse_estimate, 1e-12);
  EXPECT_NE(ra.metrics.rmse_estimate, ra.metrics.rmse_truth);
  // Outside the replica there is no estimate: a clear error, not a NaN metric.
  EXPECT_THROW(load_scenario(kDir + "/configs/paper/scenario.yaml", est_set), ConfigError);
}

// The docs' central claim, from the trace: 2019's GPS fixes are ~0.44 s old at LPE while LPE
// corrects against its state saved ~0.29 s ago, so the estimate lags the vehicle (best lag of
// p^(t) against p(t - tau) in the steady state 0.05-0.2 s; the notes' 1-D estimate ~0.12 s);
// with the assumed delay matched the lag is much smaller.
TEST(SitlReplicaRun, EstimateLagsTheTruthWithTheDelayMismatch) {
  const std::vector<std::string> set = {"duration=40", "metrics.window_start=20",
                                        "output.rate=100"};
  Seen authors, matched;
  ASSERT_TRUE(simulate(load_scenario(kDir + "/configs/sitl/2019.yaml", set), &authors).ok());
  auto mset = set;
  mset.push_back("sitl.delays=matched");
  ASSERT_TRUE(simulate(load_scenario(kDir + "/configs/sitl/2019.yaml", mset), &matched).ok());
  const double lag_a = 0.01 * authors.best_lag(20.0, 40);
  const double lag_m = 0.01 * matched.best_lag(20.0, 40);
  EXPECT_GT(lag_a, 0.05);
  EXPECT_LT(lag_a, 0.2);
  EXPECT_LT(lag_m, lag_a - 0.04);
  // The ages behind it: fixes 0.41-0.48 s old at fusion, LPE's residual against a state
  // 0.29-0.35 s old (authors) or at least the fix's mean age (matched).
  double age = 0.0, state_a = 0.0, state_m = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < authors.t.size(); ++i)
    if (authors.t[i] >= 20.0) {
      age += authors.gps_age[i];
      state_a += authors.gps_state_age[i];
      state_m += matched.gps_state_age[i];
      ++n;
    }
  age /= n;
  state_a /= n;
  state_m /= n;
  EXPECT_GT(age, 0.40);
  EXPECT_LT(age, 0.49);
  EXPECT_GT(state_a, 0.29);
  EXPECT_LT(state_a, 0.36);
  EXPECT_GT(state_m, age - 0.02);
}

// The delay ablations take the saved state they say: at fusion the fix is ~0.44 s old (2019);
// `matched` assumes that age but LPE takes the newest saved state older than it (the history is
// saved >= HIST_STEP = 50 ms apart, so on average ~half a save interval older: -20..-35 ms);
// `nearest` takes the saved state nearest the assumed age (|mean| < 15 ms: what is left is the
// LPE tick on which the fix arrives); `per_fix` the one nearest each fix's own age (mean within
// 3 ms; the spread is the history's spacing, below `nearest`'s).
TEST(SitlReplicaRun, DelayAblationsTakeTheSavedStateTheyClaim) {
  struct Ages {
    double mean = 0.0, std = 0.0;
  };
  auto fix_minus_state = [](const std::string& delays) {
    Seen seen;
    const Scenario s = load_scenario(
        kDir + "/configs/sitl/2019.yaml",
        {"duration=40", "metrics.window_start=20", "output.rate=100", "sitl.delays=" + delays});
    EXPECT_TRUE(simulate(s, &seen).ok()) << delays;
    double sum = 0.0, sq = 0.0;
    int n = 0;
    for (std::size_t i = 0; i < seen.t.size(); ++i)
      if (seen.t[i] >= 20.0 && std::isfinite(seen.gps_age[i]) &&
          std::isfinite(seen.gps_state_age[i])) {
        const double d = seen.gps_age[i] - seen.gps_state_age[i];
        sum += d;
        sq += d * d;
        ++n;
      }
    EXPECT_GT(n, 1000) << delays;
    const double mean = sum / n;
    return Ages{mean, std::sqrt(std::max(0.0, sq / n - mean * mean))};
  };
  const Ages matched = fix_minus_state("matched");
  const Ages nearest = fix_minus_state("nearest");
  const Ages per_fix = fix_minus_state("per_fix");
  EXPECT_LT(matched.mean, -0.020);
  EXPECT_GT(matched.mean, -0.035);
  EXPECT_LT(std::abs(nearest.mean), 0.015);
  EXPECT_LT(std::abs(per_fix.mean), 0.003);
  EXPECT_LT(per_fix.std, nearest.std);
}
