// Controller plug-ins (include/dobibs/plugin.h): loading and its faults, the scenario keys and
// their strict checks, flights in every loop, faults at the boundary as recorded run statuses,
// and the built-in SE(3) law flown through the ABI bit for bit.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "dobibs/core/controller_registry.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/plugin/host.hpp"
#include "dobibs/sim/simulator.hpp"

using namespace dobibs;
namespace fs = std::filesystem;

namespace {

std::string lib(const std::string& name) {
  return std::string(DOBIBS_TEST_PLUGIN_DIR) + "/libplugin_" + name + ".so";
}

std::string load_error(const std::string& path) {
  try {
    plugin::load(path);
  } catch (const plugin::PluginError& e) {
    return e.what();
  }
  return "";
}

std::string config_error(const std::vector<std::string>& overrides) {
  try {
    default_scenario(overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

std::vector<std::string> pd(std::vector<std::string> more = {}, const std::string& name = "pd") {
  std::vector<std::string> o = {"controller.type=plugin", "controller.plugin.library=" + lib(name),
                                "duration=8", "metrics.window_start=2"};
  o.insert(o.end(), more.begin(), more.end());
  return o;
}

struct Recorder final : SampleSink {
  std::vector<std::vector<double>> rows;
  void on_sample(const TraceSample& s) override {
    std::vector<double> r = {s.t, s.command.thrust};
    r.insert(r.end(), s.state.begin(), s.state.end());
    r.insert(r.end(), s.command.torque.data(), s.command.torque.data() + 3);
    r.insert(r.end(), s.log.begin(), s.log.end());
    r.insert(r.end(), s.plant.rotor_thrust.data(), s.plant.rotor_thrust.data() + 4);
    rows.push_back(std::move(r));
  }
};

}  // namespace

TEST(PluginLoad, EveryFaultOfTheLibraryIsAClearError) {
  EXPECT_NE(load_error("/nonexistent/libx.so").find("no such file"), std::string::npos);
  EXPECT_NE(load_error(DOBIBS_TEST_PLUGIN_DIR).find("not a regular file"), std::string::npos);
  const fs::path text = fs::temp_directory_path() / "dobibs_not_a_library.so";
  std::ofstream(text) << "not an ELF file\n";
  EXPECT_NE(load_error(text.string()).find("cannot be loaded as a shared library"),
            std::string::npos);
  EXPECT_NE(load_error(lib("nosym"))
                .find("not a dobibs-sim plug-in: it exports no "
                      "dobibs_plugin_entry"),
            std::string::npos);
  EXPECT_NE(load_error(lib("abi"))
                .find("built for plug-in ABI version 99, this dobibs-sim "
                      "speaks version 1"),
            std::string::npos);
  EXPECT_NE(load_error(lib("refuse_version")).find("refused plug-in ABI version 1"),
            std::string::npos);
  EXPECT_NE(load_error(lib("bad_table")).find("logs[2] ('a_cmd') declares 0 values"),
            std::string::npos);
  EXPECT_EQ(load_error(lib("pd")), "");
  const auto p = plugin::load(lib("pd"));
  EXPECT_EQ(p, plugin::load(lib("pd"))) << "one load per file";
  EXPECT_EQ(p->name(), "PD");
  ASSERT_EQ(p->params().size(), 7u);
  EXPECT_EQ(p->params()[6].kind, PluginParamValue::Kind::kBoolean);
  EXPECT_EQ(channel_values(p->logs()), 12);
}

TEST(PluginConfig, ParamsAreCheckedAgainstThePluginsSchema) {
  const Scenario s =
      default_scenario(pd({"controller.plugin.params={k_p: 6, feedforward: false}"}));
  ASSERT_EQ(s.controller.type, ControllerParams::Type::kPlugin);
  const auto& ps = s.controller.plugin().params;
  ASSERT_EQ(ps.size(), 7u);
  EXPECT_EQ(ps[0].name, "k_p");
  EXPECT_EQ(ps[0].value, 6.0);
  EXPECT_EQ(ps[1].value, 3.0) << "default";
  EXPECT_EQ(ps[6].value, 0.0);
  std::string e = config_error(pd({"controller.plugin.params={k_q: 6}"}));
  EXPECT_NE(e.find("unknown key 'controller.plugin.params.k_q' (did you mean 'k_p'?)"),
            std::string::npos)
      << e;
  e = config_error(pd({"controller.plugin.params={k_p: -1}"}));
  EXPECT_NE(e.find("controller.plugin.params.k_p: expected a number in [0, 10000], got '-1'"),
            std::string::npos)
      << e;
  e = config_error(pd({"controller.plugin.params={feedforward: 3}"}));
  EXPECT_NE(e.find("controller.plugin.params.feedforward: expected true or false"),
            std::string::npos)
      << e;
  // The plug-in's own verdict (its create) is a config error naming the key.
  e = config_error(pd({"controller.plugin.params={k_R: 0}"}));
  EXPECT_NE(e.find("controller.plugin.params: "), std::string::npos) << e;
  EXPECT_NE(e.find("k_R and k_omega must be positive"), std::string::npos) << e;
  e = config_error({"controller.type=plugin"});
  EXPECT_NE(e.find("controller.plugin.library: expected the path of the plug-in's shared library"),
            std::string::npos)
      << e;
  e = config_error({"controller.type=plugin", "controller.plugin.library=" + lib("abi")});
  EXPECT_NE(e.find("controller.plugin.library: "), std::string::npos) << e;
  EXPECT_NE(e.find("ABI version 99"), std::string::npos) << e;
}

TEST(PluginConfig, LibraryIsRelativeToTheConfigFileAndDumpRoundTrips) {
  const fs::path dir = fs::temp_directory_path() / "dobibs_plugin_cfg";
  fs::create_directories(dir / "laws");
  fs::copy_file(lib("pd"), dir / "laws" / "libpd.so", fs::copy_options::overwrite_existing);
  std::ofstream(dir / "s.yaml") << "controller:\n  type: plugin\n  plugin:\n"
                                << "    library: laws/libpd.so\n    params: {k_d: 2.5}\n";
  const Scenario s = load_scenario((dir / "s.yaml").string());
  EXPECT_EQ(s.controller.plugin().library, (dir / "laws" / "libpd.so").string());
  EXPECT_EQ(s.controller.plugin().params[1].value, 2.5);
  const std::string once = dump_scenario(s);
  EXPECT_NE(once.find("k_d: 2.5"), std::string::npos) << once;
  EXPECT_NE(once.find("feedforward: true"), std::string::npos) << once;
  const Scenario back = scenario_from_tree(parse_yaml(once, "dump"));
  EXPECT_EQ(dump_scenario(back), once);
  // A key of the plug-in's file from the command line starts from the file's values.
  const Scenario over = with_overrides(s, {"controller.plugin.params.k_p=7"});
  EXPECT_EQ(over.controller.plugin().params[0].value, 7.0);
  EXPECT_EQ(over.controller.plugin().params[1].value, 2.5);
}

TEST(PluginFlight, FliesSampledContinuousAndInTheSitlPipeline) {
  for (const auto& mode :
       std::vector<std::vector<std::string>>{{"controller.mode=sampled"},
                                             {"controller.mode=continuous"},
                                             {"sitl.enabled=true", "sitl.code.enabled=false"}}) {
    const Scenario s = default_scenario(pd(mode));
    Recorder rec;
    const RunResult r = simulate(s, &rec);
    SCOPED_TRACE(mode[0]);
    EXPECT_TRUE(r.ok()) << to_string(r.status) << ": " << r.reason;
    EXPECT_NEAR(r.t_end, 8.0, 1e-9);
    // A PD law without the observer in 15 m/s wind: it tracks, with an offset from the drag.
    EXPECT_LT(r.metrics.rmse, 0.6);
    ASSERT_EQ(r.controller_channels.size(), 4u);
    EXPECT_EQ(r.controller_channels[1].name, "e_p");
    ASSERT_FALSE(rec.rows.empty());
  }
}

TEST(PluginFlight, FaultsAtTheBoundaryAreRecordedStatuses) {
  struct Case {
    const char* lib;
    const char* reason;
  };
  for (const char* mode : {"sampled", "continuous"})
    for (const Case& c : {Case{"step_error", "step returned an error at t = 1"},
                          Case{"nan", "returned a non-finite thrust"},
                          Case{"log_short", "left log channel 'e_R' value 3 of 4 unwritten"},
                          Case{"log_overflow", "wrote beyond its log (11 values declared)"}}) {
      SCOPED_TRACE(std::string(c.lib) + " " + mode);
      // log_* fail at load (the check makes the law once) only when a log is asked for: the
      // flight with a trace asks for it at every sample.
      const Scenario s = default_scenario(pd({std::string("controller.mode=") + mode}, c.lib));
      Recorder rec;
      const RunResult r = simulate(s, &rec);
      EXPECT_EQ(r.status, RunStatus::kControllerError) << to_string(r.status) << " " << r.reason;
      EXPECT_NE(r.reason.find("controller 'PD': "), std::string::npos) << r.reason;
      EXPECT_NE(r.reason.find(c.reason), std::string::npos) << r.reason;
      if (std::strcmp(c.lib, "step_error") == 0 || std::strcmp(c.lib, "nan") == 0) {
        EXPECT_NEAR(r.t_end, 1.0, 0.01);
      }
    }
}

TEST(PluginFlight, Se3ThroughTheAbiIsBitIdenticalToTheBuiltInLaw) {
  for (const char* mode : {"sampled", "continuous"}) {
    SCOPED_TRACE(mode);
    const std::vector<std::string> common = {std::string("controller.mode=") + mode, "duration=20",
                                             "metrics.window_start=5",
                                             "actuator.allocation=thrust_priority"};
    std::vector<std::string> builtin = common, through = common;
    builtin.insert(builtin.end(), {"controller.type=se3", "controller.se3.k_x=[20, 21, 22]",
                                   "controller.se3.psi_d=0.1"});
    through.insert(through.end(),
                   {"controller.type=plugin", "controller.plugin.library=" + lib("se3"),
                    "controller.plugin.params={k_x_x: 20, k_x_y: 21, k_x_z: 22, psi_d: 0.1}"});
    Recorder a, b;
    const RunResult ra = simulate(default_scenario(builtin), &a);
    const RunResult rb = simulate(default_scenario(through), &b);
    EXPECT_EQ(to_string(ra.status), to_string(rb.status));
    EXPECT_EQ(ra.stats.rhs_evals, rb.stats.rhs_evals);
    ASSERT_EQ(a.rows.size(), b.rows.size());
    ASSERT_GT(a.rows.size(), 1000u);
    for (std::size_t k = 0; k < a.rows.size(); ++k) {
      ASSERT_EQ(a.rows[k].size(), b.rows[k].size());
      ASSERT_EQ(std::memcmp(a.rows[k].data(), b.rows[k].data(), sizeof(double) * a.rows[k].size()),
                0)
          << "sample " << k << " at t = " << a.rows[k][0];
    }
    EXPECT_EQ(std::memcmp(&ra.metrics.rmse, &rb.metrics.rmse, sizeof(double)), 0);
  }
}
