// Named laws of a sweep (`laws:`): several plug-ins and variants of a built-in law side by side,
// by name in run ids, per_controller and paired.reference, by label in records and summaries,
// and a caller's (Python) law flown through SweepRunOptions::laws.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "dobibs/core/controller_registry.hpp"
#include "dobibs/io/sweep.hpp"

using namespace dobibs;
namespace fs = std::filesystem;

namespace {

const std::string kPd = std::string(DOBIBS_TEST_PLUGIN_DIR) + "/libplugin_pd.so";
const std::string kSe3 = std::string(DOBIBS_TEST_PLUGIN_DIR) + "/libplugin_se3.so";

/// A sweep file in a fresh directory: `body` after a paper scenario of 3 s.
struct LawSweep {
  fs::path dir, file;
  explicit LawSweep(const std::string& body) {
    static int n = 0;
    dir = fs::temp_directory_path() /
          ("dobibs_sweep_laws_" + std::to_string(::getpid()) + "_" + std::to_string(n++));
    fs::remove_all(dir);
    fs::create_directories(dir);
    file = dir / "sweep.yaml";
    std::ofstream(file) << "name: laws\n"
                           "scenarios:\n"
                           "  - name: paper\n"
                           "    file: " DOBIBS_SOURCE_DIR
                           "/configs/paper/scenario.yaml\n"
                           "    set: {duration: 3, metrics.window_start: 1}\n"
                        << body;
  }
  ~LawSweep() { fs::remove_all(dir); }
  SweepSpec load() const { return load_sweep(file.string()); }
};

/// Runs `spec` into DIR/out and checks that the two controllers' runs of each seed index are
/// bit-identical (status ok, RMSE, torque RMS, RHS evaluations).
void expect_pairs_identical(const LawSweep& sw, const SweepSpec& spec, long seeds) {
  SweepRunOptions o;
  o.output_dir = (sw.dir / "out").string();
  run_sweep(spec, o);
  const auto recs = read_run_records({o.output_dir}, spec);
  ASSERT_EQ(recs.size(), static_cast<std::size_t>(2 * seeds));
  for (long seed = 0; seed < seeds; ++seed) {
    const RunRecord &a = recs.at(2 * seed), &b = recs.at(2 * seed + 1);
    EXPECT_EQ(a.status, "ok");
    EXPECT_EQ(b.status, "ok");
    EXPECT_EQ(a.metrics.rmse, b.metrics.rmse);
    EXPECT_EQ(a.metrics.max_error, b.metrics.max_error);
    EXPECT_EQ(a.metrics.torque_rms, b.metrics.torque_rms);
    EXPECT_EQ(a.stats.rhs_evals, b.stats.rhs_evals);
  }
}

std::string load_error(const std::string& body) {
  try {
    LawSweep(body).load();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(accepted)";
}

}  // namespace

TEST(SweepNamedLaws, TwoPluginsAndABuiltInVariantEachFlyTheirOwnKeys) {
  const LawSweep sw(
      "controllers: [dob_ibs, pd, pd_soft, bs_500]\n"
      "laws:\n"
      "  pd: {type: plugin, label: PD, plugin: {library: " +
      kPd +
      "}}\n"
      "  pd_soft:\n"
      "    type: plugin\n"
      "    label: PD k_p=3\n"
      "    plugin: {library: " +
      kPd +
      ", params: {k_p: 3}}\n"
      "  bs_500: {type: bs, label: BS at 500 Hz, mode: sampled, rate: 500}\n"
      "per_controller:\n"
      "  pd_soft: {controller.plugin.params.k_d: 2.5}\n"
      "seeds: 2\n");
  const SweepSpec spec = sw.load();
  ASSERT_EQ(spec.controllers.size(), 4u);
  EXPECT_EQ(spec.controllers[0].label, "DOB-IBS");
  EXPECT_EQ(spec.controllers[1].label, "PD");
  EXPECT_EQ(spec.controllers[2].label, "PD k_p=3");
  EXPECT_EQ(spec.controllers[3].type, ControllerParams::Type::kBS);
  EXPECT_EQ(reference_controller(spec), 0);  // DOB-IBS, the default
  for (const RunSpec& r : expand(spec)) {
    SCOPED_TRACE(r.id);
    const SweepController& law = spec.controllers[r.controller_index];
    EXPECT_NE(r.id.find("/" + law.name + "/"), std::string::npos);
    const Scenario s = resolve_run(spec, r);
    EXPECT_EQ(s.controller.type, law.type);
    if (law.name == "pd" || law.name == "pd_soft") {
      const auto& params = s.controller.plugin().params;
      std::map<std::string, double> p;
      for (const auto& v : params) p[v.name] = v.value;
      EXPECT_EQ(p.at("k_p"), law.name == "pd" ? 4.0 : 3.0);  // the library's default, or set
      EXPECT_EQ(p.at("k_d"), law.name == "pd" ? 3.0 : 2.5);  // per_controller by law name
    }
    if (law.name == "bs_500") {
      EXPECT_EQ(s.controller.mode, ControllerParams::Mode::kSampled);
      EXPECT_EQ(s.controller.rate, 500.0);
    }
  }
  // Two laws of the same library are different configurations.
  EXPECT_NE(spec.group_digests[1], spec.group_digests[2]);

  // Flown: records and summaries name each law by its label; the plug-in's runs equal the same
  // plug-in flown alone by its scenario keys.
  const fs::path out = sw.dir / "out";
  SweepRunOptions o;
  o.output_dir = out.string();
  o.jobs = 2;
  const SweepOutcome res = run_sweep(spec, o);
  EXPECT_EQ(res.ran, 8);
  const auto recs = read_run_records({out.string()}, spec);
  ASSERT_EQ(recs.size(), 8u);
  const std::string md = write_summaries(out.string(), spec, recs);
  for (const char* label : {"| PD |", "| PD k_p=3 |", "| BS at 500 Hz |", "PD − DOB-IBS"})
    EXPECT_NE(md.find(label), std::string::npos) << label;
  std::stringstream csv;
  csv << std::ifstream(out / "runs.csv").rdbuf();
  EXPECT_NE(csv.str().find(",paper/g000/pd_soft/s001,paper,0,-,PD k_p=3,1,"), std::string::npos)
      << csv.str().substr(0, 600);
  for (const auto& [i, rec] : recs) {
    const SweepController& law = spec.controllers[rec.spec.controller_index];
    if (law.name != "pd") continue;
    Scenario alone = resolve_run(spec, rec.spec);
    EXPECT_EQ(rec.status, "ok");
    EXPECT_EQ(simulate(alone).metrics.rmse, rec.metrics.rmse);
  }
}

TEST(SweepNamedLaws, PairedReferenceByNameOrLabel) {
  const std::string laws =
      "controllers: [dob_ibs, pd]\n"
      "laws: {pd: {type: plugin, label: My PD, plugin: {library: " +
      kPd + "}}}\n";
  EXPECT_EQ(reference_controller(LawSweep(laws + "paired: {reference: pd}\n").load()), 1);
  EXPECT_EQ(reference_controller(LawSweep(laws + "paired: {reference: My PD}\n").load()), 1);
  const std::string e = load_error(laws + "paired: {reference: pd2}\n");
  EXPECT_NE(e.find("paired.reference: expected one of the sweep's controllers (dob_ibs, pd)"),
            std::string::npos)
      << e;
}

TEST(SweepNamedLaws, TheSE3PluginInASweepEqualsTheBuiltInLaw) {
  // Every built-in law could be a plug-in: SE(3) through the ABI, beside the built-in SE(3), on
  // paired seeds, gives the same records bit for bit (their configurations differ, so their
  // config hashes do).
  const LawSweep sw(
      "controllers: [se3, se3_plugin]\n"
      "laws: {se3_plugin: {type: plugin, label: SE(3) plug-in, plugin: {library: " +
      kSe3 + "}}}\nseeds: 2\n");
  expect_pairs_identical(sw, sw.load(), 2);
}

TEST(SweepNamedLaws, ThePdWrittenInCppFliesTheCPdsBits) {
  // examples/plugins/pd_cpp (dobibs/plugin.hpp) is examples/plugins/pd's law: one sweep, paired
  // seeds, the same records.
  const std::string cpp = std::string(DOBIBS_TEST_PLUGIN_DIR) + "/libplugin_pd_cpp.so";
  const LawSweep sw(
      "controllers: [pd_c, pd_cpp]\n"
      "laws:\n"
      "  pd_c: {type: plugin, plugin: {library: " +
      kPd +
      ", params: {k_i: 0.5}}}\n"
      "  pd_cpp: {type: plugin, plugin: {library: " +
      cpp +
      ", params: {k_i: 0.5}}}\n"
      "seeds: 2\n");
  expect_pairs_identical(sw, sw.load(), 2);
  // An exception in the C++ law's constructor is the plug-in's error message.
  const std::string e = load_error(
      "controllers: [pd_cpp]\nlaws: {pd_cpp: {type: plugin, plugin: "
      "{library: " +
      cpp + ", params: {k_R: 0}}}}\n");
  EXPECT_NE(e.find("k_R and k_omega must be positive"), std::string::npos) << e;
}

TEST(SweepNamedLaws, BadLawEntriesAreConfigErrorsNamingTheKey) {
  const std::string lib = "plugin: {library: " + kPd + "}";
  const std::pair<std::string, std::string> cases[] = {
      {"controllers: [dob_ibs, pd]\nlaws: {pd: {label: x, " + lib + "}}\n",
       "laws.pd.type: expected one of"},
      {"controllers: [dob_ibs, pd]\nlaws: {pd: {type: pid, " + lib + "}}\n",
       "laws.pd.type: expected one of bs, dob_bs, ibs, dob_ibs, se3, px4, plugin, python, got "
       "'pid'"},
      {"controllers: [dob_ibs, se3]\nlaws: {se3: {type: plugin, " + lib + "}}\n",
       "laws.se3: 'se3' is a built-in law's name"},
      {"controllers: [dob_ibs]\nlaws: {pd: {type: plugin, " + lib + "}}\n",
       "laws.pd: defined but not listed in controllers"},
      {"controllers: [dob_ibs, pd]\nlaws: {pd: {type: plugin, label: DOB-IBS, " + lib + "}}\n",
       "have the same label 'DOB-IBS'"},
      {"controllers: [dob_ibs, pd]\nlaws: {pd: {type: plugin, label: 'a|b', " + lib + "}}\n",
       "laws.pd.label: expected a label of 1 to 80 characters"},
      {"controllers: [dob_ibs, 'p d']\nlaws: {'p d': {type: plugin, " + lib + "}}\n",
       "laws.p d: expected a name of 1 to 240 characters"},
      {"controllers: [dob_ibs, pd]\n", "controllers[]: expected one of"},
      {"controllers: [dob_ibs, pd]\nlaws: {pd: {type: plugin}}\n",
       "controller.plugin.library: expected the path"},
      {"controllers: [dob_ibs, pd]\nlaws: {pd: {type: plugin, plugin: {library: " + kPd +
           ", params: {k_pp: 1}}}}\n",
       "unknown key 'controller.plugin.params.k_pp' (did you mean 'k_p'?)"},
      {"controllers: [dob_ibs, pd]\nlaws: {pd: {type: plugin, plugin: {library: nowhere.so}}}\n",
       "nowhere.so"},
      {"controllers: [dob_ibs, pd]\nlaws: {pd: {type: bs, gains: {k9: 1}}}\n",
       "unknown key 'controller.gains.k9'"},
      {"controllers: [dob_ibs, pd]\nlaws: [pd]\n", "laws: expected a mapping NAME:"},
      {"controllers: [dob_ibs, pd]\nlaws: {pd: plugin}\n", "laws.pd: expected a mapping"},
      {"controllers: [dob_ibs, py]\nlaws: {py: {type: python, mode: continuous}}\n",
       "laws.py: a Python law runs sampled"},
  };
  for (const auto& [body, want] : cases) {
    SCOPED_TRACE(body);
    const std::string e = load_error(body);
    EXPECT_NE(e.find(want), std::string::npos) << e;
  }
}

TEST(SweepNamedLaws, ACallersLawFliesEachRunOnAFreshInstance) {
  const LawSweep sw(
      "controllers: [dob_ibs, mine]\n"
      "laws: {mine: {type: python, label: Mine, mode: sampled}}\n"
      "seeds: 3\ntraces: all\n");
  const SweepSpec spec = sw.load();
  EXPECT_TRUE(spec.controllers[1].python);
  // Without the law the sweep refuses to start, naming it and what to do.
  SweepRunOptions o;
  o.output_dir = (sw.dir / "out").string();
  try {
    run_sweep(spec, o);
    ADD_FAILURE() << "a sweep without its Python law ran";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("laws.mine: a Python law (type: python) is flown from "
                                         "Python: dobibs.sweep(spec, laws={'mine':"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(o.output_dir));
  // The caller's law here: the built-in SE(3) law made by the factory (what a Python law's
  // factory does with its class), one instance per run.
  std::atomic<int> made{0};
  CallerLaw law;
  law.make = [&](const Scenario& s) -> ControllerFactory {
    EXPECT_EQ(s.controller.mode, ControllerParams::Mode::kSampled);
    return [&made](const ControllerParams& cp, const VehicleParams& vp) {
      ++made;
      ControllerParams se3 = cp;
      se3.select(ControllerParams::Type::kSE3);
      return make_controller(se3, vp);
    };
  };
  {
    Scenario s = resolve_run(spec, run_at(spec, 1));
    s.controller.select(ControllerParams::Type::kSE3);
    law.log_channels = make_controller(s.controller, s.vehicle)->log_channels();
  }
  o.laws["mine"] = law;
  o.jobs = 2;
  const SweepOutcome res = run_sweep(spec, o);
  EXPECT_EQ(res.ran, 6);
  EXPECT_EQ(res.failed, 0);
  EXPECT_GE(made.load(), 3);
  const auto recs = read_run_records({o.output_dir}, spec);
  ASSERT_EQ(recs.size(), 6u);
  for (const auto& [i, rec] : recs) EXPECT_EQ(rec.status, "ok") << rec.reason;
  EXPECT_TRUE(fs::exists(trace_path(o.output_dir, recs.at(1).spec)));
}
