// Sweeps: expansion, paired seeds, determinism across thread counts, shards and order, resume,
// and the summary statistics.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "../src/io/sweep/journal.hpp"  // the journal format itself (private to src/io)
#include "../src/io/sweep/records.hpp"
#include "dobibs/core/sensors.hpp"
#include "dobibs/core/wind.hpp"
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

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << text;
}

/// The journal of an unsharded sweep in `dir`.
fs::path journal_of(const fs::path& dir) { return dir / "journal" / "0-of-1.journal"; }

/// The journal's lines (without LF).
std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

/// The (last) R line of run `index` in a journal text.
std::string record_line(const std::string& journal, long index) {
  std::string found;
  for (const auto& l : lines_of(journal))
    if (l.rfind("R\t" + std::to_string(index) + "\t", 0) == 0) found = l;
  return found;
}

/// The journal without the R lines of the given runs (as if they had never finished).
std::string without_records(const std::string& journal, const std::set<long>& gone) {
  std::string out;
  for (const auto& l : lines_of(journal)) {
    bool drop = false;
    for (long i : gone) drop = drop || l.rfind("R\t" + std::to_string(i) + "\t", 0) == 0;
    if (!drop) out += l + "\n";
  }
  return out;
}

/// A small sweep file in a fresh temporary directory.
struct SmallSweep {
  fs::path dir;
  fs::path file;
  explicit SmallSweep(const std::string& extra = "") {
    dir = fs::temp_directory_path() /
          ("dobibs_sweep_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter()++));
    fs::remove_all(dir);
    fs::create_directories(dir);
    file = dir / "sweep.yaml";
    std::ofstream(file) << "name: small\n"
                           "controllers: [bs, dob_ibs]\n"
                           "scenarios:\n"
                           "  - name: paper\n"
                           "    file: " DOBIBS_SOURCE_DIR
                           "/configs/paper/scenario.yaml\n"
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
  EXPECT_EQ(resolve_run(spec, runs[2]).controller.backstepping().gains.k1, 3.0);
  EXPECT_EQ(resolve_run(spec, runs.back()).controller.backstepping().gains.k1, 4.0);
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

namespace {
/// Two scenarios that differ only in the wind mean, with the given extra keys on the second.
std::string two_winds(const std::string& second_extra) {
  return "name: winds\n"
         "controllers: [dob_ibs]\n"
         "scenarios:\n"
         "  - name: w15\n"
         "    file: " DOBIBS_SOURCE_DIR
         "/configs/paper/scenario.yaml\n"
         "    set: {wind.mean: [0, -15, 0]}\n"
         "  - name: w20\n"
         "    file: " DOBIBS_SOURCE_DIR
         "/configs/paper/scenario.yaml\n"
         "    set: {wind.mean: [0, -20, 0]}\n" +
         second_extra + "seeds: 4\nbase_seed: 7\n";
}
}  // namespace

TEST(SweepSeeds, PairedAcrossScenariosUnlessAScenarioOptsOut) {
  SmallSweep paired("");
  std::ofstream(paired.file) << two_winds("");
  const auto spec = load_sweep(paired.file.string());
  const auto runs = expand(spec);
  ASSERT_EQ(runs.size(), 8u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(runs[k].seed, runs[4 + k].seed) << k;
    EXPECT_EQ(runs[k].seed, derive_seed(std::uint64_t{7}, static_cast<std::uint64_t>(k)));
  }
  const Scenario a = resolve_run(spec, runs[1]), b = resolve_run(spec, runs[5]);
  ASSERT_EQ(a.seed, b.seed);
  // The wind innovations: with w(0) = W, w_k - W is the same sequence for both means.
  WindProcess wa(a.wind, derive_seed(a.seed, "wind")), wb(b.wind, derive_seed(b.seed, "wind"));
  double spread = 0;
  for (int i = 0; i < 2000; ++i) {
    wa.step();
    wb.step();
    EXPECT_NEAR((wa.current() - a.wind.mean - (wb.current() - b.wind.mean)).norm(), 0.0, 1e-12)
        << i;
    spread = std::max(spread, (wa.current() - a.wind.mean).norm());
  }
  EXPECT_GT(spread, 1.0);  // the wind did move: the check compared real innovations
  // The sensor noise: the same truth gives the same measurement in both scenarios.
  SensorSuite sa(a.sensors, derive_seed(a.seed, "sensors")),
      sb(b.sensors, derive_seed(b.seed, "sensors"));
  Measurement truth;
  truth.p = Vec3(0.5, 0.5, -1);
  truth.v = Vec3(0.1, 0.2, 0.3);
  truth.omega = Vec3(0.01, 0.02, 0.03);
  truth.R = Mat3::Identity();
  int noisy = 0;
  for (int i = 0; i < 200; ++i) {
    const double t = 0.004 * i;
    for (int c = 0; c < 4; ++c)
      if (sa.sampled(c)) {
        sa.sample(c, t, truth);
        sb.sample(c, t, truth);
      }
    const Measurement ma = sa.read(t + 0.1, truth), mb = sb.read(t + 0.1, truth);
    EXPECT_EQ(ma.p, mb.p);
    EXPECT_EQ(ma.v, mb.v);
    EXPECT_EQ(ma.omega, mb.omega);
    EXPECT_EQ(ma.R, mb.R);
    noisy += (ma.p - truth.p).norm() > 0;
  }
  EXPECT_GT(noisy, 0);  // the paper scenario's sensors are noisy: the equality is not trivial

  // Opting out: pair_seeds: false salts with the scenario's name, seed_salt with its text.
  SmallSweep own("");
  std::ofstream(own.file) << two_winds("    pair_seeds: false\n");
  const auto r2 = expand(load_sweep(own.file.string()));
  EXPECT_EQ(r2[0].seed, runs[0].seed);
  EXPECT_EQ(r2[4].seed,
            derive_seed(derive_seed(std::uint64_t{7}, std::string_view("w20")), std::uint64_t{0}));
  EXPECT_NE(r2[4].seed, r2[0].seed);
  SmallSweep salted("");
  std::ofstream(salted.file) << two_winds("    seed_salt: w20\n");
  EXPECT_EQ(expand(load_sweep(salted.file.string()))[4].seed, r2[4].seed);
  SmallSweep both("");
  std::ofstream(both.file) << two_winds("    pair_seeds: false\n    seed_salt: x\n");
  EXPECT_THROW(load_sweep(both.file.string()), ConfigError);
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
  // Resume: drop two records and run again; only those two run.
  run_into(s.dir / "re", 2, {});
  const auto runs = expand(spec);
  write(journal_of(s.dir / "re"), without_records(read(journal_of(s.dir / "re")), {3, 7}));
  const auto again = run_into(s.dir / "re", 2, {});
  EXPECT_EQ(again.ran, 2);
  EXPECT_EQ(again.skipped, static_cast<long>(runs.size()) - 2);
  // One journal per shard, appended across invocations: no file per run.
  EXPECT_EQ(journal::files((s.dir / "sh").string()).size(), 3u);
  EXPECT_EQ(journal::files((s.dir / "re").string()).size(), 1u);
  EXPECT_FALSE(fs::exists(s.dir / "re" / "runs"));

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

// A journal entry's checksum: every single-byte change of a valid record line makes it invalid
// (FNV-1a changes with any single byte: each step is a bijection of the state), and every
// truncation too; the public reader reports it instead of using it, and resume re-runs it.
TEST(SweepResume, EveryByteFlipAndTruncationOfARecordIsRejectedAndRerun) {
  SmallSweep s;
  const auto spec = load_sweep(s.file.string());
  SweepRunOptions o;
  o.output_dir = (s.dir / "out").string();
  o.jobs = 2;
  run_sweep(spec, o);
  const RunSpec run = expand(spec).front();
  const fs::path jf = journal_of(o.output_dir);
  const std::string journal_text = read(jf);
  const std::string good = record_line(journal_text, run.index);
  ASSERT_FALSE(good.empty());
  auto valid = [&](const std::string& line) {
    char kind = 0;
    std::vector<std::string> fields;
    std::string why;
    return journal::decode(line, kind, fields, why) && kind == 'R' &&
           records::decode(fields, spec).record.has_value();
  };
  ASSERT_TRUE(valid(good));
  for (size_t i = 0; i < good.size(); ++i) {
    std::string bad = good;
    bad[i] = static_cast<char>(bad[i] ^ 0x01);
    EXPECT_FALSE(valid(bad)) << "byte " << i << " of\n" << good;
  }
  for (size_t n = 0; n < good.size(); ++n) EXPECT_FALSE(valid(good.substr(0, n))) << n;
  // Re-signed with another configuration hash or seed: a valid entry, but not of this run.
  {
    char kind = 0;
    std::vector<std::string> f;
    std::string why;
    ASSERT_TRUE(journal::decode(good, kind, f, why));
    auto other = f;
    other[3] = records::hex16(run_config_hash(spec, run) ^ 1);
    EXPECT_NE(records::decode(other, spec).problem.find("another configuration"),
              std::string::npos);
    other = f;
    other[2] = "12345";
    EXPECT_NE(records::decode(other, spec).problem.find("seed"), std::string::npos);
    other = f;
    other[0] = "999999";
    EXPECT_NE(records::decode(other, spec).problem.find("names no run"), std::string::npos);
  }
  // Through the public reader: a damaged record is reported, not used, and run again; the
  // re-run appends the same record as the first run.
  std::string damaged = journal_text;
  damaged.replace(damaged.find(good), good.size(), good.substr(0, good.size() / 2) + "x");
  write(jf, damaged);
  std::vector<RejectedRun> rejected;
  EXPECT_EQ(read_run_records({o.output_dir}, spec, &rejected).count(run.index), 0u);
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_EQ(rejected[0].id, run.id);  // its index and id still agree: named in the message
  // The record's line: the runs finish in any order across the two workers.
  const auto line =
      1 + std::count(journal_text.begin(), journal_text.begin() + journal_text.find(good), '\n');
  EXPECT_NE(
      rejected[0].problem.find("0-of-1.journal:" + std::to_string(line) + ": checksum mismatch"),
      std::string::npos)
      << rejected[0].problem;
  const auto again = run_sweep(spec, o);
  EXPECT_EQ(again.ran, 1);
  EXPECT_EQ(again.rerun, 1);
  EXPECT_EQ(record_line(read(jf), run.index), good);
}

// The journal survives a process killed while appending: the torn last line is ignored by
// readers, and cut back (not appended to) by the next writer.
TEST(SweepJournal, TornLastLineIsIgnoredAndRepaired) {
  SmallSweep s;
  const auto spec = load_sweep(s.file.string());
  SweepRunOptions o;
  o.output_dir = (s.dir / "out").string();
  run_sweep(spec, o);
  const fs::path jf = journal_of(o.output_dir);
  const std::string full = read(jf);
  const long n = run_count(spec);
  // Drop the last two records and the session end, and leave half of the next record.
  std::string text = without_records(full, {n - 1, n - 2});
  text = text.substr(0, text.rfind("E\t"));
  const std::string last = record_line(full, n - 1);
  write(jf, text + last.substr(0, last.size() / 2));
  const RecordSet set({o.output_dir}, spec, [](const RejectedRun& r) {
    ADD_FAILURE() << "a torn last line was reported: " << r.problem;
  });
  EXPECT_EQ(set.size(), n - 2);
  EXPECT_EQ(set.torn(), 1);
  const auto out = run_sweep(spec, o);
  EXPECT_EQ(out.ran, 2);
  EXPECT_EQ(out.rerun, 0);
  const std::string repaired = read(jf);
  EXPECT_EQ(repaired.find(last.substr(0, last.size() / 2) + "S\t"), std::string::npos);
  EXPECT_EQ(RecordSet({o.output_dir}, spec).size(), n);
  for (const auto& l : lines_of(repaired)) {
    if (l == journal::kMagic) continue;
    char kind = 0;
    std::vector<std::string> f;
    std::string why;
    EXPECT_TRUE(journal::decode(l, kind, f, why)) << l;
  }
}

// One process per shard's journal: a second one is refused while the first holds it (a
// lock of the open file, so this holds between two opens in one process as between processes).
TEST(SweepJournal, ASecondWriterOfTheSameShardIsRefused) {
  SmallSweep s;
  const fs::path out = s.dir / "out";
  journal::Session session;
  session.shard = "0/1";
  session.pid = 4242;
  session.host = "somewhere";
  session.started = "2024-01-01T00:00:00Z";
  session.fields = records::field_names();
  journal::Writer first(out.string(), {}, session, nullptr);
  try {
    journal::Writer second(out.string(), {}, session, nullptr);
    ADD_FAILURE() << "two writers of one journal";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("being run by another process (pid 4242 on host somewhere"), std::string::npos)
        << m;
  }
  // Another shard is another file.
  journal::Writer other(out.string(), {1, 2}, session, nullptr);
}

// A directory of the old layout (one file per run) is refused with the reason and the remedy.
TEST(SweepJournal, OldLayoutIsRefusedWithAClearMessage) {
  SmallSweep s;
  const auto spec = load_sweep(s.file.string());
  const fs::path out = s.dir / "old";
  fs::create_directories(out / "runs" / "paper" / "g000" / "bs");
  write(out / "runs" / "paper" / "g000" / "bs" / "s000.run",
        "id paper/g000/bs/s000\nindex 0\ncode_version 0.1.0 (8c24dc5)\nend\n");
  SweepRunOptions o;
  o.output_dir = out.string();
  try {
    run_sweep(spec, o);
    ADD_FAILURE() << "an old-layout directory was resumed";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("old layout"), std::string::npos) << m;
    EXPECT_NE(m.find("0.1.0 (8c24dc5)"), std::string::npos) << m;
    EXPECT_NE(m.find("new -o directory"), std::string::npos) << m;
  }
  EXPECT_THROW(RecordSet({out.string()}, spec), ConfigError);
}

TEST(SweepStatistics, StudentTailsMatchClosedForms) {
  // dof 1 is Cauchy: P(|T| >= t) = 1 - (2/pi) atan t; dof 2: 1 - t / sqrt(2 + t^2).
  for (double t : {0.0, 0.3, 1.0, 2.5, 12.0, 80.0}) {
    EXPECT_NEAR(student_t_two_sided_p(t, 1), 1 - 2 / M_PI * std::atan(t), 1e-14) << t;
    EXPECT_NEAR(student_t_two_sided_p(-t, 2), 1 - t / std::sqrt(2 + t * t), 1e-14) << t;
  }
  // dof 4: F(t) = 1/2 + (3/4) s (1 - s^2/3) with s = t / sqrt(4 + t^2), so
  // P(|T| >= t) = 1 - (3/2) s + (1/2) s^3.
  for (double t : {0.5, 2.0, 7.0}) {
    const double s = t / std::sqrt(4 + t * t);
    EXPECT_NEAR(student_t_two_sided_p(t, 4), 1 - 1.5 * s + 0.5 * s * s * s, 1e-14) << t;
  }
  // The 0.975 quantiles, exact: closed forms for dof 1 and 2, otherwise the root of the
  // regularised incomplete beta computed by mpmath at 30 digits (scipy.stats.t.ppf is only good
  // to ~1e-9 here: 4.302652729911 for dof 2 against the exact 4.302652729749).
  EXPECT_NEAR(t_quantile_975(1), std::tan(M_PI * 0.475), 1e-11);
  EXPECT_NEAR(t_quantile_975(2), std::sqrt(2 * 0.9025 / (1 - 0.9025)),
              1e-12);  // t/sqrt(2+t^2) = 0.95
  EXPECT_NEAR(t_quantile_975(19), 2.09302405440830974, 1e-12);
  EXPECT_NEAR(t_quantile_975(60), 2.00029782201426048, 1e-12);
  EXPECT_NEAR(t_quantile_975(1000), 1.96233908082640846, 1e-12);
  EXPECT_TRUE(std::isnan(t_quantile_975(0)));
}

TEST(SweepStatistics, PairedStatisticsByHand) {
  // d = {0.1, 0.3, 0.2}: mean 0.2, sd 0.1, t = 0.2 / (0.1 / sqrt 3) = 2 sqrt 3 on 2 dof, so
  // p = 1 - t / sqrt(2 + t^2) = 1 - 2 sqrt 3 / sqrt 14.
  const auto s = paired_statistics({0.1, 0.3, 0.2});
  EXPECT_EQ(s.n, 3);
  EXPECT_NEAR(s.mean, 0.2, 1e-15);
  EXPECT_NEAR(s.stddev, 0.1, 1e-15);
  EXPECT_NEAR(s.ci95, std::sqrt(2 * 0.9025 / (1 - 0.9025)) * 0.1 / std::sqrt(3.0), 1e-13);
  EXPECT_NEAR(s.p, 1 - 2 * std::sqrt(3.0) / std::sqrt(14.0), 1e-13);
  const auto one = paired_statistics({0.5});
  EXPECT_EQ(one.n, 1);
  EXPECT_EQ(one.mean, 0.5);
  EXPECT_TRUE(std::isnan(one.ci95) && std::isnan(one.p));
  EXPECT_EQ(paired_statistics({0.0, 0.0}).p, 1.0);  // identical pairs: no evidence of a difference
  EXPECT_TRUE(std::isnan(paired_statistics({0.1, 0.1}).p));
}

TEST(SweepStatistics, MeanStdAndStudentConfidenceInterval) {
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
  const double sd =
      std::sqrt(((0.1 - 0.7 / 3) * (0.1 - 0.7 / 3) + (0.2 - 0.7 / 3) * (0.2 - 0.7 / 3) +
                 (0.4 - 0.7 / 3) * (0.4 - 0.7 / 3)) /
                2);
  EXPECT_NEAR(a.stddev, sd, 1e-15);
  EXPECT_NEAR(a.ci95, std::sqrt(2 * 0.9025 / (1 - 0.9025)) * sd / std::sqrt(3.0), 1e-12);
}

TEST(SweepStatistics, PairedDifferencesAgainstReferenceControllerAndGridPoint) {
  SmallSweep s;  // controllers [bs, dob_ibs], grid k1 in {3, 4}, seeds 0..2
  const auto spec = load_sweep(s.file.string());
  std::map<long, RunRecord> recs;
  // rmse = base(controller) + grid step + seed effect: differences are known exactly.
  const double seed_effect[] = {0.0, 0.05, 0.2};
  for (const auto& r : expand(spec)) {
    RunRecord rec;
    rec.spec = r;
    rec.status = "ok";
    const bool bs = spec.controllers[r.controller_index].type == ControllerParams::Type::kBS;
    rec.metrics.rmse =
        (bs ? 0.3 + 0.01 * r.seed_index : 0.1) + 0.5 * r.grid + seed_effect[r.seed_index];
    recs[r.index] = rec;
  }
  recs[2].status = "diverged";  // g000 bs s001: its pair with dob_ibs s001 is left out
  const auto aggs = aggregate(spec, recs);
  ASSERT_EQ(aggs.size(), 4u);  // g000 bs, g000 dob_ibs, g001 bs, g001 dob_ibs
  // BS - DOB-IBS at g000: seeds 0 and 2 only: differences 0.2 and 0.22.
  EXPECT_EQ(aggs[0].ref_pairs, 2);
  EXPECT_NEAR(aggs[0].ref_diff_mean, 0.21, 1e-15);
  EXPECT_NEAR(aggs[0].ref_diff_ci95,
              std::tan(M_PI * 0.475) * (0.02 / std::sqrt(2.0)) / std::sqrt(2.0), 1e-10);
  // t = 0.21 / 0.01 = 21 on 1 dof: p = 1 - (2/pi) atan 21.
  EXPECT_NEAR(aggs[0].ref_diff_p, 1 - 2 / M_PI * std::atan(21.0), 1e-12);
  // The reference (DOB-IBS, the default) is not compared with itself.
  EXPECT_EQ(aggs[1].ref_pairs, 0);
  EXPECT_TRUE(std::isnan(aggs[1].ref_diff_mean));
  // At g001 all three pairs: differences 0.2, 0.21, 0.22.
  EXPECT_EQ(aggs[2].ref_pairs, 3);
  EXPECT_NEAR(aggs[2].ref_diff_mean, 0.21, 1e-14);
  // Grid point 1 minus grid point 0 (the default reference), same controller: exactly 0.5.
  EXPECT_EQ(aggs[0].grid_pairs, 0);
  EXPECT_EQ(aggs[2].grid_pairs, 2);  // bs s001 failed at g000
  EXPECT_NEAR(aggs[2].grid_diff_mean, 0.5, 1e-14);
  EXPECT_NEAR(aggs[2].grid_diff_ci95, 0.0, 1e-14);
  EXPECT_EQ(aggs[3].grid_pairs, 3);
  EXPECT_NEAR(aggs[3].grid_diff_mean, 0.5, 1e-14);
}

TEST(SweepStatistics, PairedReferencesAreConfigurable) {
  SmallSweep s("paired: {reference: bs, grid_reference: 1}\n");
  const auto spec = load_sweep(s.file.string());
  EXPECT_EQ(spec.paired_reference, 0);
  EXPECT_EQ(spec.grid_reference, 1);
  SmallSweep by_display("paired: {reference: DOB-IBS}\n");
  EXPECT_EQ(load_sweep(by_display.file.string()).paired_reference, 1);
  auto message = [](const std::string& extra) {
    SmallSweep bad(extra);
    try {
      load_sweep(bad.file.string());
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(
      message("paired: {reference: ibs}\n")
          .find(
              "paired.reference: expected one of the sweep's controllers (bs, dob_ibs), got 'ibs'"),
      std::string::npos);
  EXPECT_NE(message("paired: {grid_reference: 2}\n").find("paired.grid_reference"),
            std::string::npos);
  EXPECT_NE(message("paired: {refrence: bs}\n").find("unknown key 'paired.refrence'"),
            std::string::npos);
}

TEST(SweepSpecErrors, BadSpecsAreConfigErrors) {
  auto bad = [](const std::string& body) {
    SmallSweep s;
    std::ofstream(s.file) << body;
    EXPECT_THROW(load_sweep(s.file.string()), ConfigError) << body;
  };
  bad("name: x\nbase: " DOBIBS_SOURCE_DIR "/configs/paper/scenario.yaml\ncontrollers: [pid]\n");
  bad("name: x\nbase: " DOBIBS_SOURCE_DIR "/configs/paper/scenario.yaml\nseeds: 0\n");
  bad("name: x\nbase: " DOBIBS_SOURCE_DIR
      "/configs/paper/scenario.yaml\ngrid: {wind.sigma: [[1, 2]]}\n");
  bad("name: x\nbase: " DOBIBS_SOURCE_DIR
      "/configs/paper/scenario.yaml\ngrid: {controller.gainz.k1: [1]}\n");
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
                     "output, paper_rmse, paired, slurm"),
            std::string::npos)
      << top;
  const std::string entry = message("scenarios:\n  - {name: a, fle: x.yaml}\n");
  EXPECT_NE(entry.find("unknown key 'scenarios[].fle' (did you mean 'file'?); expected one of: "
                       "name, file, set, pair_seeds, seed_salt"),
            std::string::npos)
      << entry;
  const std::string seed =
      message("name: x\nbase: " DOBIBS_SOURCE_DIR "/configs/paper/scenario.yaml\nbase_seed: -1\n");
  EXPECT_NE(seed.find("base_seed: expected a non-negative integer below 2^64, got '-1'"),
            std::string::npos)
      << seed;
  const std::string seeds =
      message("name: x\nbase: " DOBIBS_SOURCE_DIR "/configs/paper/scenario.yaml\nseeds: 2.5\n");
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
  std::string expected =
      "index,id,scenario,grid,grid_label,controller.gains.k1,controller,seed_index,seed,status,"
      "reason,t_end";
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

// The controller's tagged choice in a sweep: a scenario may set keys of several laws, and each
// controller of the sweep reads its own (the others' keys are dropped with the type switch);
// a grid key of another law than a listed controller's is refused when the sweep is loaded.
TEST(SweepControllers, EachLawReadsItsOwnKeys) {
  const fs::path dir =
      fs::temp_directory_path() / ("dobibs_sweep_laws_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path f = dir / "laws.yaml";
  std::ofstream(f) << "controllers: [dob_ibs, se3, px4]\n"
                      "scenarios:\n"
                      "  - name: paper\n"
                      "    file: " DOBIBS_SOURCE_DIR
                      "/configs/paper/scenario.yaml\n"
                      "    set: {duration: 2, metrics.window_start: 1, controller.gains.k1: 3,\n"
                      "          controller.se3.k_x: [20, 20, 30], controller.px4.MPC_XY_P: 1.1}\n"
                      "seeds: 1\n"
                      "per_controller:\n"
                      "  se3: {actuator.allocation: thrust_priority, controller.se3.psi_d: 0.5}\n"
                      "grid:\n"
                      "  controller.rate: [250, 500]\n";
  const auto spec = load_sweep(f.string());
  const auto runs = expand(spec);
  ASSERT_EQ(runs.size(), 6u);
  for (const auto& r : runs) {
    const Scenario s = resolve_run(spec, r);
    EXPECT_EQ(s.controller.type, spec.controllers[r.controller_index].type);
    EXPECT_EQ(s.controller.rate, r.grid == 0 ? 250.0 : 500.0);  // the loop's keys apply to all
    if (spec.controllers[r.controller_index].type == ControllerParams::Type::kDobIBS) {
      EXPECT_EQ(s.controller.backstepping().gains.k1, 3.0);
    }
    if (spec.controllers[r.controller_index].type == ControllerParams::Type::kSE3) {
      EXPECT_EQ(s.controller.se3().k_x, Vec3(20, 20, 30));
      EXPECT_EQ(s.controller.se3().psi_d, 0.5);  // per_controller
    }
    // per_controller applies to its controller's runs only.
    EXPECT_EQ(s.actuator.allocation == ActuatorParams::Allocation::kThrustPriority,
              spec.controllers[r.controller_index].type == ControllerParams::Type::kSE3);
    if (spec.controllers[r.controller_index].type == ControllerParams::Type::kPX4) {
      EXPECT_EQ(s.controller.px4().MPC_XY_P, 1.1);
    }
  }
  std::ofstream(f) << "controllers: [dob_ibs, se3]\n"
                      "base: " DOBIBS_SOURCE_DIR
                      "/configs/paper/scenario.yaml\n"
                      "grid:\n"
                      "  controller.gains.k1: [3, 4]\n";
  try {
    load_sweep(f.string());
    ADD_FAILURE() << "a backstepping grid key with se3 listed was accepted";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("controller.gains"), std::string::npos) << m;
    EXPECT_NE(m.find("backstepping laws"), std::string::npos) << m;
    EXPECT_NE(m.find("not of controller.type se3"), std::string::npos) << m;
  }
  // per_controller names one of the sweep's controllers.
  std::ofstream(f) << "controllers: [dob_ibs]\n"
                      "base: " DOBIBS_SOURCE_DIR
                      "/configs/paper/scenario.yaml\n"
                      "per_controller: {se3: {actuator.allocation: thrust_priority}}\n";
  try {
    load_sweep(f.string());
    ADD_FAILURE() << "per_controller of an unlisted controller was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(
        std::string(e.what()).find("per_controller.se3: expected one of the sweep's controllers"),
        std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

namespace {
/// Every scalar leaf of a tree, as (dotted key path, node): list elements as key[i].
void leaves(const ConfigNode& n, const std::string& path,
            std::vector<std::pair<std::string, const ConfigNode*>>& out) {
  if (n.kind == ConfigNode::Kind::kMap)
    for (const auto& [k, v] : n.map) leaves(v, path.empty() ? k : path + "." + k, out);
  else if (n.kind == ConfigNode::Kind::kSeq)
    for (size_t i = 0; i < n.seq.size(); ++i)
      leaves(n.seq[i], path + "[" + std::to_string(i) + "]", out);
  else
    out.emplace_back(path, &n);
}
/// The node at a path made by leaves().
ConfigNode* at(ConfigNode& root, const std::string& path) {
  ConfigNode* n = &root;
  std::string part;
  std::istringstream in(path);
  while (std::getline(in, part, '.')) {
    std::string key = part;
    std::vector<int> idx;
    while (key.back() == ']') {
      const auto open = key.rfind('[');
      idx.insert(idx.begin(), std::stoi(key.substr(open + 1)));
      key = key.substr(0, open);
    }
    n = n->find(key);
    if (!n) return nullptr;
    for (int i : idx) n = &n->seq.at(i);
  }
  return n;
}
}  // namespace

// The configuration digest stands in for the dump: change any one value of a resolved scenario
// (every numeric and boolean leaf of its dump, with and without the SITL section) and the
// digest changes exactly when the dump does.
TEST(SweepConfigHash, DigestChangesExactlyWhenTheDumpDoes) {
  for (const std::vector<std::string>& ov :
       std::vector<std::vector<std::string>>{{}, {"sitl.preset=2020"}}) {
    const Scenario base = default_scenario(ov);
    const std::string base_dump = dump_scenario(base);
    const std::uint64_t base_digest = scenario_digest(base);
    const ConfigNode tree = parse_yaml(base_dump, "<dump>");
    std::vector<std::pair<std::string, const ConfigNode*>> all;
    leaves(tree, "", all);
    int changed = 0, tried = 0;
    for (const auto& [path, node] : all) {
      std::vector<std::string> variants;
      if (node->scalar == "true" || node->scalar == "false") {
        variants.push_back(node->scalar == "true" ? "false" : "true");
      } else {
        char* end = nullptr;
        const double v = std::strtod(node->scalar.c_str(), &end);
        if (end && *end == '\0' && !node->scalar.empty() && std::isfinite(v))
          for (double w : {v * 1.25 + 0.125, v * 0.8, v + 1.0}) {
            std::ostringstream o;
            o.precision(17);
            o << w;
            variants.push_back(o.str());
          }
      }
      for (const auto& text : variants) {
        ConfigNode t = tree;
        ConfigNode* leaf = at(t, path);
        ASSERT_NE(leaf, nullptr) << path;
        leaf->scalar = text;
        Scenario s;
        try {
          s = scenario_from_tree(t);
        } catch (const ConfigError&) {
          continue;  // out of range for this key: not a scenario
        }
        ++tried;
        const bool dump_differs = dump_scenario(s) != base_dump;
        EXPECT_EQ(scenario_digest(s) != base_digest, dump_differs) << path << " = " << text;
        changed += dump_differs;
        break;  // one accepted change per leaf
      }
    }
    // Every numeric and boolean leaf of the dump (113 without sitl: a dump holds the chosen
    // alternative of each "one of N" section only), and the changes were real ones (a few SITL
    // ones are not).
    EXPECT_GT(tried, 105);
    EXPECT_GT(changed, 105);
  }
}

// A run's configuration hash covers the wind file's content, not its path: editing the CSV
// invalidates the records; moving it (or naming it by another path) does not.
TEST(SweepConfigHash, WindCsvCountsByContent) {
  SmallSweep s;
  const fs::path csv = s.dir / "wind.csv";
  write(csv, "t,wn,we,wd\n0,1,2,0\n10,1,3,0\n");
  const fs::path scen = s.dir / "scen.yaml";
  write(scen, "base: " DOBIBS_SOURCE_DIR
              "/configs/paper/scenario.yaml\nduration: 2\nmetrics: {window_start: 1}\n"
              "wind: {model: csv, csv: {path: wind.csv}}\n");
  write(s.file, "name: w\ncontrollers: [dob_ibs]\nscenarios:\n  - {name: a, file: scen.yaml}\n");
  const auto before = load_sweep(s.file.string());
  // The same sweep loaded by a relative path from its directory: the same digests.
  const auto cwd = fs::current_path();
  fs::current_path(s.dir);
  const auto relative = load_sweep("sweep.yaml");
  fs::current_path(cwd);
  EXPECT_EQ(relative.group_digests, before.group_digests);
  // The same content at another path.
  fs::create_directories(s.dir / "moved");
  fs::copy_file(csv, s.dir / "moved" / "wind.csv");
  write(scen, read(scen).replace(read(scen).find("path: wind.csv"), 14, "path: moved/wind.csv"));
  EXPECT_EQ(load_sweep(s.file.string()).group_digests, before.group_digests);
  // Edited content.
  write(s.dir / "moved" / "wind.csv", "t,wn,we,wd\n0,1,2,0\n10,1,3.5,0\n");
  const auto edited = load_sweep(s.file.string());
  EXPECT_NE(edited.group_digests, before.group_digests);
  const RunSpec r = run_at(before, 0);
  EXPECT_NE(run_config_hash(edited, r), run_config_hash(before, r));
}

namespace {
/// The summary statistics computed the plain way, group by group over every record (the
/// definition the one-pass summary must reproduce bit for bit).
std::vector<Aggregate> naive_aggregate(const SweepSpec& spec,
                                       const std::map<long, RunRecord>& runs) {
  const int G = grid_size(spec), C = static_cast<int>(spec.controllers.size());
  const int ref_c = reference_controller(spec);
  std::vector<Aggregate> out;
  std::map<std::tuple<int, int, int>, std::map<int, double>> by_seed;
  for (int sc = 0; sc < static_cast<int>(spec.scenarios.size()); ++sc)
    for (int g = 0; g < G; ++g)
      for (int c = 0; c < C; ++c) {
        Aggregate a;
        std::vector<const RunRecord*> ok;
        for (const auto& [i, r] : runs) {
          if (r.spec.scenario != sc || r.spec.grid != g || r.spec.controller_index != c) continue;
          if (r.status == "ok" && std::isfinite(r.metrics.rmse))
            ok.push_back(&r);
          else
            ++a.failed;
        }
        a.n = static_cast<long>(ok.size());
        if (a.n > 0) {
          for (const auto& af : aggregate_fields()) {
            if (!af.mean_of) continue;
            double sum = 0;
            for (auto* r : ok) sum += find_metric_field(af.mean_of)->get(r->metrics);
            af.field.set(a, sum / static_cast<double>(a.n));
          }
          if (a.n > 1) {
            double ss = 0;
            for (auto* r : ok) ss += (r->metrics.rmse - a.mean) * (r->metrics.rmse - a.mean);
            a.stddev = std::sqrt(ss / static_cast<double>(a.n - 1));
            a.ci95 = t_quantile_975(a.n - 1) * a.stddev / std::sqrt(static_cast<double>(a.n));
          }
        }
        for (auto* r : ok) by_seed[{sc, g, c}][r->spec.seed_index] = r->metrics.rmse;
        out.push_back(a);
      }
  auto diff = [](const std::map<int, double>& a, const std::map<int, double>& b) {
    std::vector<double> d;
    for (const auto& [k, x] : a)
      if (auto it = b.find(k); it != b.end()) d.push_back(x - it->second);
    return paired_statistics(d);
  };
  std::vector<double> ref_p, grid_p;
  size_t k = 0;
  for (int sc = 0; sc < static_cast<int>(spec.scenarios.size()); ++sc)
    for (int g = 0; g < G; ++g)
      for (int c = 0; c < C; ++c, ++k) {
        Aggregate& a = out[k];
        if (c != ref_c) {
          const auto d = diff(by_seed[{sc, g, c}], by_seed[{sc, g, ref_c}]);
          a.ref_pairs = d.n, a.ref_diff_mean = d.mean, a.ref_diff_ci95 = d.ci95, a.ref_diff_p = d.p;
        }
        if (g != spec.grid_reference) {
          const auto d = diff(by_seed[{sc, g, c}], by_seed[{sc, spec.grid_reference, c}]);
          a.grid_pairs = d.n, a.grid_diff_mean = d.mean, a.grid_diff_ci95 = d.ci95,
          a.grid_diff_p = d.p;
        }
        ref_p.push_back(a.ref_diff_p);
        grid_p.push_back(a.grid_diff_p);
      }
  ref_p = holm_adjust(ref_p);
  grid_p = holm_adjust(grid_p);
  for (size_t i = 0; i < out.size(); ++i) {
    out[i].ref_diff_p_holm = ref_p[i];
    out[i].grid_diff_p_holm = grid_p[i];
  }
  return out;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
}  // namespace

// The one-pass summary equals the plain group-by-group computation bit for bit, on random
// records with failures, non-finite RMSEs and missing runs, for several reference choices.
TEST(SweepStatistics, OnePassSummaryEqualsThePlainDefinition) {
  for (const std::string& extra :
       {std::string(""), std::string("paired: {reference: bs, grid_reference: 2}\n")}) {
    SmallSweep s("  controller.gains.k2: [3, 4, 5]\n" + extra);  // 2 x 3 grid points
    const auto spec = load_sweep(s.file.string());
    std::uint64_t h = 42;
    auto u = [&h] { return static_cast<double>(splitmix64(h) >> 11) * 0x1.0p-53; };
    std::map<long, RunRecord> recs;
    for (long i = 0; i < run_count(spec); ++i) {
      if (u() < 0.1) continue;  // missing
      RunRecord r;
      r.spec = run_at(spec, i);
      const double x = u();
      r.status = x < 0.1 ? "diverged" : "ok";
      r.metrics.rmse = x < 0.15 && x >= 0.1 ? NAN : 0.05 + u();
      r.metrics.max_error = u();
      r.metrics.saturation_fraction = u();
      r.metrics.thrust_rms = 15 + u();
      r.metrics.torque_rms = u();
      recs[i] = r;
    }
    const auto fast = aggregate(spec, recs), plain = naive_aggregate(spec, recs);
    ASSERT_EQ(fast.size(), plain.size());
    for (size_t i = 0; i < fast.size(); ++i)
      for (const auto& af : aggregate_fields())
        EXPECT_TRUE(same_bits(af.field.get(fast[i]), af.field.get(plain[i])))
            << "group " << i << " " << af.field.name << ": " << af.field.get(fast[i]) << " vs "
            << af.field.get(plain[i]);
  }
}

TEST(SweepStatistics, HolmAdjustmentByHand) {
  // p = (0.01, 0.04, 0.03, NaN, 0.005), m = 4: sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1
  // = 0.02, 0.03, 0.06, 0.04, made monotone: 0.02, 0.03, 0.06, 0.06.
  const auto q = holm_adjust({0.01, 0.04, 0.03, NAN, 0.005});
  EXPECT_DOUBLE_EQ(q[0], 0.03);
  EXPECT_DOUBLE_EQ(q[1], 0.06);
  EXPECT_DOUBLE_EQ(q[2], 0.06);
  EXPECT_TRUE(std::isnan(q[3]));
  EXPECT_DOUBLE_EQ(q[4], 0.02);
  EXPECT_DOUBLE_EQ(holm_adjust({0.5, 0.9})[1], 1.0);  // capped at 1
  EXPECT_DOUBLE_EQ(holm_adjust({0.5, 0.9})[0], 1.0);  // monotone: max(2 * 0.5, 0.9) capped
}

// The default reference is DOB-IBS when listed (adding a baseline at the end changes nothing),
// else the first listed; a grid reference may be given by value.
TEST(SweepStatistics, DefaultReferenceIsStableAndGridReferenceByValue) {
  auto ref_of = [](const std::string& controllers, const std::string& extra = "") {
    SmallSweep s;
    write(s.file, "controllers: " + controllers +
                      "\nbase: " DOBIBS_SOURCE_DIR
                      "/configs/paper/scenario.yaml\n"
                      "grid: {controller.rate: [250, 500], metrics.window_start: [2, 3]}\n" +
                      extra);
    return load_sweep(s.file.string());
  };
  EXPECT_EQ(ref_of("[bs, dob_ibs]").paired_reference, 1);
  EXPECT_EQ(ref_of("[bs, dob_ibs, se3]").paired_reference, 1);
  EXPECT_EQ(ref_of("[dob_ibs, bs]").paired_reference, 0);
  EXPECT_EQ(ref_of("[ibs, bs, se3]").paired_reference, 0);
  EXPECT_EQ(
      ref_of("[bs]", "paired: {grid_reference: {controller.rate: 500, metrics.window_start: 2}}\n")
          .grid_reference,
      2);
  EXPECT_EQ(ref_of("[bs]",
                   "paired: {grid_reference: {controller.rate: 5.0e2, metrics.window_start: 3}}\n")
                .grid_reference,
            3);
  auto message = [&](const std::string& extra) {
    try {
      ref_of("[bs, dob_ibs]", extra);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("paired: {grid_reference: {controller.rate: 7, metrics.window_start: 2}}\n")
                .find("expected one of the grid's values of controller.rate (250, 500)"),
            std::string::npos);
  EXPECT_NE(message("paired: {grid_reference: {wind.sigma: 7}}\n")
                .find("expected a key of the sweep's grid (controller.rate, metrics.window_start)"),
            std::string::npos);
  EXPECT_NE(message("paired: {grid_reference: {metrics.window_start: 2}}\n")
                .find("match 2 grid points; give a value for every grid key (missing: "
                      "controller.rate)"),
            std::string::npos);
}
