// Sweeps: expansion, paired seeds, determinism across thread counts, shards and order, resume,
// and the summary statistics.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "dobibs/io/json.hpp"
#include "dobibs/io/record_schema.hpp"
#include "dobibs/io/sweep.hpp"

using namespace dobibs;
namespace fs = std::filesystem;

namespace {

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A small sweep file in a fresh temporary directory.
struct SmallSweep {
  fs::path dir;
  fs::path file;
  explicit SmallSweep(const std::string& extra = "") {
    dir = fs::temp_directory_path() / ("dobibs_sweep_test_" + std::to_string(::getpid()) + "_" +
                                       std::to_string(counter()++));
    fs::remove_all(dir);
    fs::create_directories(dir);
    file = dir / "sweep.yaml";
    std::ofstream(file) << "name: small\n"
                           "controllers: [bs, dob_ibs]\n"
                           "scenarios:\n"
                           "  - name: paper\n"
                           "    file: " DOBIBS_SOURCE_DIR "/configs/paper/scenario.yaml\n"
                           "    set: {duration: 2, metrics.window_start: 1}\n"
                           "seeds: 3\n"
                           "grid:\n"
                           "  controller.gains.k1: [3, 4]\n"
                        << extra;
  }
  ~SmallSweep() { fs::remove_all(dir); }
  static int& counter() {
    static int c = 0;
    return c;
  }
};

}  // namespace

TEST(SweepExpand, CartesianProductInCanonicalOrder) {
  SmallSweep s;
  const auto spec = load_sweep(s.file.string());
  const auto runs = expand(spec);
  ASSERT_EQ(runs.size(), 1u * 2 * 3 * 2);  // scenarios x grid x seeds x controllers
  EXPECT_EQ(runs[0].id, "paper/g000/bs/s000");
  EXPECT_EQ(runs[1].id, "paper/g000/dob_ibs/s000");
  EXPECT_EQ(runs.back().id, "paper/g001/dob_ibs/s002");
  for (size_t i = 0; i < runs.size(); ++i) EXPECT_EQ(runs[i].index, static_cast<long>(i));
  EXPECT_EQ(grid_label(spec, 1), "controller.gains.k1=4");
  EXPECT_EQ(resolve_run(spec, runs[2]).controller.gains.k1, 3.0);
  EXPECT_EQ(resolve_run(spec, runs.back()).controller.gains.k1, 4.0);
}

TEST(SweepSeeds, PairedAcrossControllersAndGridNotAcrossSeedIndices) {
  SmallSweep s;
  const auto runs = expand(load_sweep(s.file.string()));
  std::map<int, std::uint64_t> by_index;
  for (const auto& r : runs) {
    auto [it, fresh] = by_index.emplace(r.seed_index, r.seed);
    EXPECT_EQ(it->second, r.seed) << r.id;  // same seed for every controller and grid point
  }
  EXPECT_NE(by_index[0], by_index[1]);
  EXPECT_NE(by_index[1], by_index[2]);
}

TEST(SweepShards, PartitionTheRunsAndParseSlurmEnvironment) {
  EXPECT_FALSE(parse_shard("3/3"));
  EXPECT_FALSE(parse_shard("a/3"));
  EXPECT_FALSE(parse_shard("1"));
  ASSERT_TRUE(parse_shard("2/5"));
  EXPECT_EQ(parse_shard("2/5")->k, 2);
  ::setenv("SLURM_ARRAY_TASK_ID", "7", 1);
  ::setenv("SLURM_ARRAY_TASK_COUNT", "4", 1);
  ::setenv("SLURM_ARRAY_TASK_MIN", "5", 1);
  const auto sh = shard_from_slurm_env();
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  ::unsetenv("SLURM_ARRAY_TASK_COUNT");
  ::unsetenv("SLURM_ARRAY_TASK_MIN");
  ASSERT_TRUE(sh);
  EXPECT_EQ(sh->k, 2);
  EXPECT_EQ(sh->n, 4);
}

TEST(SweepDeterminism, IdenticalResultsForAnyJobsShardsAndResume) {
  SmallSweep s;
  const auto spec = load_sweep(s.file.string());
  auto run_into = [&](const fs::path& out, int jobs, Shard shard) {
    SweepRunOptions o;
    o.output_dir = out.string();
    o.jobs = jobs;
    o.shard = shard;
    return run_sweep(spec, o);
  };
  run_into(s.dir / "j1", 1, {});
  run_into(s.dir / "j2", 2, {});
  // Three shards into one directory, in reverse order.
  for (int k = 2; k >= 0; --k) run_into(s.dir / "sh", 1, {k, 3});
  // Resume: delete two records and run again; only those two run.
  run_into(s.dir / "re", 2, {});
  const auto runs = expand(spec);
  fs::remove(s.dir / "re" / "runs" / (runs[3].id + ".run"));
  fs::remove(s.dir / "re" / "runs" / (runs[7].id + ".run"));
  const auto again = run_into(s.dir / "re", 2, {});
  EXPECT_EQ(again.ran, 2);
  EXPECT_EQ(again.skipped, static_cast<long>(runs.size()) - 2);

  for (const char* d : {"j1", "j2", "sh", "re"})
    write_summaries((s.dir / d).string(), spec, read_run_records({(s.dir / d).string()}, spec));
  const std::string ref = read(s.dir / "j1" / "runs.csv");
  EXPECT_GT(ref.size(), 100u);
  for (const char* d : {"j2", "sh", "re"}) {
    EXPECT_EQ(read(s.dir / d / "runs.csv"), ref) << d;
    EXPECT_EQ(read(s.dir / d / "summary.csv"), read(s.dir / "j1" / "summary.csv")) << d;
    EXPECT_EQ(read(s.dir / d / "summary.h5"), read(s.dir / "j1" / "summary.h5")) << d;
  }
  // Merging shard directories gives the same records.
  const auto merged = read_run_records({(s.dir / "j1").string(), (s.dir / "sh").string()}, spec);
  EXPECT_EQ(merged.size(), runs.size());
}

TEST(SweepResume, RecordOfAnotherConfigurationIsNotReused) {
  SmallSweep s;
  auto spec = load_sweep(s.file.string());
  SweepRunOptions o;
  o.output_dir = (s.dir / "out").string();
  o.jobs = 2;
  run_sweep(spec, o);
  // Same run ids, different configuration: every run is redone.
  const auto changed = load_sweep(s.file.string(), {"controller.gains.k5=3"});
  const auto out = run_sweep(changed, o);
  EXPECT_EQ(out.skipped, 0);
  EXPECT_EQ(out.ran, static_cast<long>(expand(changed).size()));
}

TEST(SweepStatistics, MeanStdAndStudentConfidenceInterval) {
  EXPECT_NEAR(t_quantile_975(1), 12.706, 1e-3);
  EXPECT_NEAR(t_quantile_975(19), 2.093, 1e-3);
  EXPECT_NEAR(t_quantile_975(60), 2.000, 2e-3);   // tables: 2.0003
  EXPECT_NEAR(t_quantile_975(1000), 1.962, 1e-3);
  SmallSweep s;
  const auto spec = load_sweep(s.file.string());
  std::map<long, RunRecord> recs;
  const double vals[] = {0.1, 0.2, 0.4};
  for (const auto& r : expand(spec)) {
    RunRecord rec;
    rec.spec = r;
    rec.status = "ok";
    rec.metrics.rmse = vals[r.seed_index];
    rec.metrics.max_error = rec.metrics.saturation_fraction = 0;
    rec.metrics.thrust_rms = rec.metrics.torque_rms = 0;
    recs[r.index] = rec;
  }
  recs[0].status = "diverged";  // one failure is counted, not averaged
  const auto aggs = aggregate(spec, recs);
  ASSERT_EQ(aggs.size(), 4u);
  EXPECT_EQ(aggs[0].failed, 1);
  EXPECT_EQ(aggs[0].n, 2);
  const auto& a = aggs[1];  // g000 dob_ibs: all three seeds
  EXPECT_EQ(a.n, 3);
  EXPECT_NEAR(a.mean, 0.7 / 3, 1e-15);
  const double sd = std::sqrt(((0.1 - 0.7 / 3) * (0.1 - 0.7 / 3) + (0.2 - 0.7 / 3) * (0.2 - 0.7 / 3) +
                               (0.4 - 0.7 / 3) * (0.4 - 0.7 / 3)) / 2);
  EXPECT_NEAR(a.stddev, sd, 1e-15);
  EXPECT_NEAR(a.ci95, 4.303 * sd / std::sqrt(3.0), 1e-12);
}

TEST(SweepSpecErrors, BadSpecsAreConfigErrors) {
  auto bad = [](const std::string& body) {
    SmallSweep s;
    std::ofstream(s.file) << body;
    EXPECT_THROW(load_sweep(s.file.string()), ConfigError) << body;
  };
  bad("name: x\nbase: " DOBIBS_SOURCE_DIR "/configs/paper/scenario.yaml\ncontrollers: [pid]\n");
  bad("name: x\nbase: " DOBIBS_SOURCE_DIR "/configs/paper/scenario.yaml\nseeds: 0\n");
  bad("name: x\nbase: " DOBIBS_SOURCE_DIR "/configs/paper/scenario.yaml\ngrid: {wind.sigma: [[1, 2]]}\n");
  bad("name: x\nbase: " DOBIBS_SOURCE_DIR "/configs/paper/scenario.yaml\ngrid: {controller.gainz.k1: [1]}\n");
  bad("name: x\nbase: " DOBIBS_SOURCE_DIR "/configs/paper/scenario.yaml\nsedes: 3\n");
  bad("name: x\n");
}

TEST(SweepSpecErrors, KeysTheSweepSetsItselfAreRefused) {
  SmallSweep s;
  EXPECT_THROW(load_sweep(s.file.string(), {"controller.type=bs"}), ConfigError);
  EXPECT_THROW(load_sweep(s.file.string(), {"seed=3"}), ConfigError);
  SmallSweep g("  controller.type: [bs]\n");
  EXPECT_THROW(load_sweep(g.file.string()), ConfigError);
  SmallSweep b("base: " DOBIBS_SOURCE_DIR "/configs/paper/scenario.yaml\n");
  EXPECT_THROW(load_sweep(b.file.string()), ConfigError);
  // A 64-bit base seed is exact.
  SmallSweep big("base_seed: 18446744073709551615\n");
  EXPECT_EQ(load_sweep(big.file.string()).base_seed, 18446744073709551615ULL);
}

TEST(SweepSpecErrors, UnknownKeysGetTheScenarioReadersHint) {
  auto message = [](const std::string& body) {
    SmallSweep s;
    std::ofstream(s.file) << body;
    try {
      load_sweep(s.file.string());
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string top =
      message("name: x\nbase: " DOBIBS_SOURCE_DIR "/configs/paper/scenario.yaml\nsedes: 3\n");
  EXPECT_NE(top.find("sweep.yaml:3:8: unknown key 'sedes' (did you mean 'seeds'?); expected one "
                     "of: name, base, controllers, scenarios, seeds, base_seed, grid, traces, "
                     "output, paper_rmse"),
            std::string::npos)
      << top;
  const std::string entry = message("scenarios:\n  - {name: a, fle: x.yaml}\n");
  EXPECT_NE(entry.find("unknown key 'scenarios[].fle' (did you mean 'file'?); expected one of: "
                       "name, file, set"),
            std::string::npos)
      << entry;
  const std::string seed = message("name: x\nbase: " DOBIBS_SOURCE_DIR
                                   "/configs/paper/scenario.yaml\nbase_seed: -1\n");
  EXPECT_NE(seed.find("base_seed: expected a non-negative integer below 2^64, got '-1'"),
            std::string::npos)
      << seed;
  const std::string seeds = message("name: x\nbase: " DOBIBS_SOURCE_DIR
                                    "/configs/paper/scenario.yaml\nseeds: 2.5\n");
  EXPECT_NE(seeds.find("seeds: expected an integer in [1, 1000000], got '2.5'"), std::string::npos)
      << seeds;
}

TEST(SweepSpec, SweepOnlyKeysAreNotScenarioKeys) {
  const auto& top = scenario_keys();
  for (const auto& k : sweep_only_keys())
    EXPECT_EQ(std::find(top.begin(), top.end(), k), top.end()) << k;
  EXPECT_NE(std::find(sweep_only_keys().begin(), sweep_only_keys().end(), "controllers"),
            sweep_only_keys().end());
}

TEST(RecordSchema, EveryFieldReadsBackWhatItWritesAndNamesAreUnique) {
  RunMetrics m;
  SolverStats st;
  Aggregate a;
  std::set<std::string> names;
  double v = 1.0;
  for (const auto& f : metric_fields()) {
    f.set(m, v);
    EXPECT_EQ(f.get(m), v) << f.name;
    EXPECT_TRUE(names.insert(f.name).second) << f.name;
    v += 1.0;
  }
  EXPECT_EQ(m.rmse_axis, Vec3(2.0, 3.0, 4.0));  // rmse_x, rmse_y, rmse_z in that order
  for (const auto& f : solver_fields()) {
    f.set(st, v);
    EXPECT_EQ(f.get(st), v) << f.name;
    EXPECT_TRUE(names.insert(f.name).second) << f.name;
    EXPECT_EQ(std::string(f.trace_name), std::string("solver_") + f.name);
    v += 1.0;
  }
  for (const auto& af : aggregate_fields()) {
    af.field.set(a, v);
    EXPECT_EQ(af.field.get(a), v) << af.field.name;
    if (af.mean_of) {
      EXPECT_NE(find_metric_field(af.mean_of), nullptr) << af.mean_of;
    }
    v += 1.0;
  }
  EXPECT_EQ(find_metric_field("no_such_metric"), nullptr);
}

TEST(RecordSchema, RunsCsvHeaderFollowsTheSchema) {
  SmallSweep s;
  const SweepSpec spec = load_sweep(s.file.string());
  write_summaries(s.dir.string(), spec, {});
  std::string header = read(s.dir / "runs.csv");
  header = header.substr(0, header.find('\n'));
  std::string expected = "index,id,scenario,grid,grid_label,controller,seed_index,seed,status,reason,t_end";
  for (const auto& f : metric_fields()) expected += std::string(",") + f.name;
  for (const auto& f : solver_fields())
    if (f.tabled) expected += std::string(",") + f.name;
  expected += ",ticks";
  EXPECT_EQ(header, expected);
}

TEST(RecordSchema, JsonOfARunFollowsTheSchemaAndWritesNonFiniteAsNull) {
  RunMetrics m;
  m.rmse = 0.25;
  m.samples = 7;
  SolverStats st;
  st.jacobian_evals = 3;
  const Json j = run_outcome_json(m, st);
  std::vector<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.push_back(k);
  std::vector<std::string> expected;
  for (const auto& f : metric_fields()) expected.emplace_back(f.name);
  for (const auto& f : solver_fields()) expected.emplace_back(f.name);
  EXPECT_EQ(keys, expected);
  EXPECT_EQ(j["rmse"].get<double>(), 0.25);
  EXPECT_TRUE(j["max_error"].is_null());  // NaN by default
  EXPECT_EQ(j["samples"].get<long>(), 7);
  EXPECT_EQ(j["jacobian_evals"].get<long>(), 3);
  EXPECT_EQ(json_text(Json{{"a", "x\"y"}}), "{\n  \"a\": \"x\\\"y\"\n}\n");
}

TEST(CoreBoundaries, MetricsAccumulatorRejectsNanWindowAndNegativeThrustLimit) {
  EXPECT_THROW(MetricsAccumulator(std::nan(""), 1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(MetricsAccumulator(0.0, 1.0, -1.0), std::invalid_argument);
  MetricsAccumulator empty(2.0, 1.0, 0.0);  // start after end: nothing collected
  EXPECT_EQ(empty.result().samples, 0);
  EXPECT_TRUE(std::isnan(empty.result().rmse));
}
