// The strict YAML loader (io/config.hpp): every bundled config loads, the paper config is the
// built-in default, dump-config is a fixed point, `base:` chains and section files merge as
// documented, `--set` overrides, and errors name the file, line, key, expectation and value.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <random>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include "dobibs/core/controller_registry.hpp"
#include "dobibs/core/wind.hpp"
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/io/sweep.hpp"
#include "dobibs/sim/simulator.hpp"

using namespace dobibs;
namespace fs = std::filesystem;

namespace {

const fs::path kRepo = DOBIBS_SOURCE_DIR;
const fs::path kPaper = kRepo / "configs" / "paper" / "scenario.yaml";

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Scenario files under configs/: *.yaml, not under configs/sweeps/, without a top-level
/// `controllers:` key (those are sweep files).
std::vector<fs::path> scenario_configs() {
  std::vector<fs::path> out;
  const fs::path root = kRepo / "configs";
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (!e.is_regular_file() || e.path().extension() != ".yaml") continue;
    const fs::path rel = fs::relative(e.path(), root);
    if (!rel.empty() && *rel.begin() == "sweeps") continue;
    const ConfigNode top = parse_yaml(slurp(e.path()), e.path().string());
    if (top.kind == ConfigNode::Kind::kMap && top.find("controllers")) continue;
    out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// The ConfigError message of `f()`; fails the test if nothing (or something else) is thrown.
template <class F>
std::string config_error(F&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected ConfigError, got another exception: " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected ConfigError, nothing was thrown";
  return {};
}

void expect_contains(const std::string& message, std::initializer_list<std::string> parts) {
  for (const auto& p : parts)
    EXPECT_NE(message.find(p), std::string::npos) << "missing '" << p << "' in: " << message;
}

/// A fresh directory under temp_directory_path(), removed at the end of each test.
class ConfigTempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::random_device rd;
    dir_ = fs::temp_directory_path() /
           ("dobibs-config-" + std::string(info->name()) + "-" + std::to_string(rd()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  /// Write `text` to dir/name (creating subdirectories) and return the path.
  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  /// A `base:` line naming the paper scenario (absolute, so that any file location works).
  static std::string paper_base() { return "base: " + kPaper.string() + "\n"; }

  fs::path dir_;
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// The bundled configs
// ---------------------------------------------------------------------------------------------

TEST(ConfigFiles, EveryScenarioConfigLoads) {
  const auto files = scenario_configs();
  // configs/examples (2), configs/paper (9 scenarios), configs/verify, configs/vehicles: at least
  // the paper's and the verification scenario must be found, or the scan itself is broken.
  ASSERT_GE(files.size(), 11u);
  EXPECT_NE(std::find(files.begin(), files.end(), kPaper), files.end());
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    if (f.parent_path().filename() == "vehicles") {
      // A vehicle section file: must load as the `vehicle` section of the paper scenario.
      try {
        ConfigNode tree = load_tree(kPaper.string());
        set_path(tree, "vehicle", load_tree(f.string()), f.string());
        const Scenario s = scenario_from_tree(tree);
        EXPECT_GT(s.vehicle.mass, 0.0);
      } catch (const ConfigError& e) {
        ADD_FAILURE() << e.what();
      }
      continue;
    }
    try {
      const Scenario s = load_scenario(f.string());
      EXPECT_FALSE(s.name.empty());
      EXPECT_GT(s.duration, 0.0);
      ASSERT_TRUE(s.metrics.window_end.has_value());
      EXPECT_LT(s.metrics.window_start, *s.metrics.window_end);
      ASSERT_TRUE(s.controller.model.mass && s.controller.model.inertia &&
                  s.controller.model.gravity &&
                  (!std::holds_alternative<BacksteppingParams>(s.controller.law) ||
                   s.controller.backstepping().initial_thrust))
          << "derived defaults not resolved";
    } catch (const ConfigError& e) {
      ADD_FAILURE() << e.what();
    }
  }
}

TEST(ConfigFiles, SweepFilesAreNotScenarios) {
  // The exclusion rule of EveryScenarioConfigLoads is exercised: table1.yaml is a sweep.
  const auto files = scenario_configs();
  const fs::path table1 = kRepo / "configs" / "paper" / "table1.yaml";
  ASSERT_TRUE(fs::exists(table1));
  EXPECT_EQ(std::find(files.begin(), files.end(), table1), files.end());
}

TEST(ConfigFiles, PaperScenarioIsTheDefault) {
  Scenario file = load_scenario(kPaper.string());
  Scenario builtin = default_scenario();
  file.output.path = builtin.output.path;
  EXPECT_EQ(dump_scenario(file), dump_scenario(builtin));
}

TEST(ConfigFiles, PaperControllerVariantsDifferOnlyInTypeModeNameAndPath) {
  for (const char* type : {"bs", "dob_bs", "ibs", "dob_ibs"}) {
    for (const bool continuous : {false, true}) {
      const std::string stem = std::string(type) + (continuous ? "_continuous" : "");
      SCOPED_TRACE(stem);
      Scenario v = load_scenario((kRepo / "configs" / "paper" / (stem + ".yaml")).string());
      EXPECT_EQ(to_string(v.controller.type), std::string(type));
      EXPECT_EQ(v.controller.mode == ControllerParams::Mode::kContinuous, continuous);
      Scenario ref = default_scenario();
      v.name = ref.name;
      v.output.path = ref.output.path;
      v.controller.select(ref.controller.type);
      v.controller.mode = ref.controller.mode;
      EXPECT_EQ(dump_scenario(v), dump_scenario(ref));
    }
  }
}

TEST(ConfigFiles, DumpIsAFixedPoint) {
  auto check = [](const Scenario& s, const std::string& what) {
    SCOPED_TRACE(what);
    const std::string once = dump_scenario(s);
    Scenario back;
    try {
      back = scenario_from_tree(parse_yaml(once, what + " (dumped)"));
    } catch (const ConfigError& e) {
      FAIL() << "the dump does not load back: " << e.what() << "\n" << once;
    }
    EXPECT_EQ(dump_scenario(back), once);
  };
  check(default_scenario(), "default_scenario()");
  for (const auto& f : scenario_configs()) {
    if (f.parent_path().filename() == "vehicles") continue;
    check(load_scenario(f.string()), f.string());
  }
}

TEST(ConfigFiles, DumpRoundTripsDoublesExactly) {
  Scenario s = default_scenario();
  s.vehicle.mass = 0.1 + 0.2;  // 0.30000000000000004
  s.initial.position = Vec3(1.0 / 3.0, -2.0 / 3.0, -1e-7);
  s.wind.step = std::nextafter(0.004, 1.0);
  s.duration = 59.999999999999993;
  s.seed = 18446744073709551615ull;
  const Scenario back = scenario_from_tree(parse_yaml(dump_scenario(s), "dump"));
  EXPECT_EQ(back.vehicle.mass, s.vehicle.mass);
  EXPECT_EQ(back.initial.position, s.initial.position);
  EXPECT_EQ(back.wind.step, s.wind.step);
  EXPECT_EQ(back.duration, s.duration);
  EXPECT_EQ(back.seed, s.seed);
}

TEST(ConfigFiles, DumpShowsResolvedDerivedDefaults) {
  // The paper file leaves the controller's model and u(0) unset: dump-config shows what runs.
  const ConfigNode t = parse_yaml(dump_scenario(load_scenario(kPaper.string())), "dump");
  const ConfigNode* c = t.find("controller");
  ASSERT_TRUE(c);
  const ConfigNode* model = c->find("model");
  ASSERT_TRUE(model && model->find("mass") && c->find("initial_thrust"));
  EXPECT_EQ(model->find("mass")->scalar, "1.6");
  EXPECT_EQ(node_to_double(*c->find("initial_thrust"), "u0"), 1.6 * 9.81);
  ASSERT_TRUE(t.find("metrics") && t.find("metrics")->find("window_end"));
  EXPECT_EQ(t.find("metrics")->find("window_end")->scalar, "60");
}

// ---------------------------------------------------------------------------------------------
// Trees, base chains and section files
// ---------------------------------------------------------------------------------------------

TEST(ConfigTree, NodesRememberFileLineAndColumn) {
  const ConfigNode t = parse_yaml("a: 1\nb:\n  c: [1, 2, 3]\n  d: x\n", "t.yaml");
  ASSERT_EQ(t.kind, ConfigNode::Kind::kMap);
  const ConfigNode* b = t.find("b");
  ASSERT_TRUE(b && b->find("c") && b->find("d"));
  EXPECT_EQ(t.find("a")->where(), "t.yaml:1:4");
  EXPECT_EQ(b->find("c")->kind, ConfigNode::Kind::kSeq);
  EXPECT_EQ(b->find("c")->seq.at(2).where(), "t.yaml:3:13");
  EXPECT_EQ(b->find("d")->where(), "t.yaml:4:6");
  // Keys keep file order.
  EXPECT_EQ(t.map.at(0).first, "a");
  EXPECT_EQ(t.map.at(1).first, "b");
}

TEST(ConfigTree, MergeOverridesScalarsAndKeepsTheRest) {
  ConfigNode base = parse_yaml("x: 1\ns: {a: 1, b: 2}\nl: [1, 2, 3]\n", "base");
  merge_into(base, parse_yaml("s: {b: 3, c: 4}\nl: [9]\ny: 5\n", "over"));
  EXPECT_EQ(base.find("x")->scalar, "1");
  EXPECT_EQ(base.find("s")->find("a")->scalar, "1");
  EXPECT_EQ(base.find("s")->find("b")->scalar, "3");
  EXPECT_EQ(base.find("s")->find("b")->file, "over");
  EXPECT_EQ(base.find("s")->find("c")->scalar, "4");
  EXPECT_EQ(base.find("l")->seq.size(), 1u);  // lists are replaced, not merged
  EXPECT_EQ(base.find("y")->scalar, "5");
}

TEST(ConfigTree, MergeReplacesASectionWhoseTypeChanges) {
  ConfigNode base = parse_yaml("trajectory: {type: figure8, A: 1, B: 2}\n", "base");
  merge_into(base, parse_yaml("trajectory: {type: circle, radius: 3}\n", "over"));
  const ConfigNode* t = base.find("trajectory");
  EXPECT_EQ(t->find("type")->scalar, "circle");
  EXPECT_EQ(t->find("radius")->scalar, "3");
  EXPECT_FALSE(t->find("A"));
  EXPECT_FALSE(t->find("B"));
  // Same type: merged. Other sections with a `type` (controller) always merge.
  ConfigNode c = parse_yaml("controller: {type: dob_ibs, rate: 50}\n", "base");
  merge_into(c, parse_yaml("controller: {type: bs}\n", "over"));
  EXPECT_EQ(c.find("controller")->find("rate")->scalar, "50");
  merge_into(base, parse_yaml("trajectory: {type: circle, period: 5}\n", "over2"));
  EXPECT_EQ(base.find("trajectory")->find("radius")->scalar, "3");
  EXPECT_EQ(base.find("trajectory")->find("period")->scalar, "5");
}

TEST_F(ConfigTempDir, BaseChainMergesThreeLevels) {
  write("a.yaml", paper_base() +
                      "name: level-a\nduration: 30\nmetrics: {window_start: 10}\n"
                      "controller: {gains: {k1: 3, k2: 3}}\n");
  write("sub/b.yaml",
        "base: ../a.yaml\nduration: 25\ncontroller:\n  gains: {k1: 2}\n  rate: 500\n");
  const std::string c = write("sub/deeper/c.yaml", "base: ../b.yaml\nvehicle: {mass: 2}\n");
  const Scenario s = load_scenario(c);
  EXPECT_EQ(s.vehicle.mass, 2.0);                        // c
  EXPECT_EQ(s.duration, 25.0);                           // b over a
  EXPECT_EQ(s.controller.rate, 500.0);                   // b
  EXPECT_EQ(s.controller.backstepping().gains.k1, 2.0);  // b over a
  EXPECT_EQ(s.controller.backstepping().gains.k2, 3.0);  // a, nested key kept beside b's
  EXPECT_EQ(s.controller.backstepping().gains.k3, 4.0);  // paper
  EXPECT_EQ(s.name, "level-a");                          // a
  EXPECT_EQ(s.metrics.window_start, 10.0);               // a
  EXPECT_EQ(s.vehicle.inertia, Vec3(0.03, 0.03, 0.05));  // paper, via its vehicle file
  EXPECT_EQ(s.controller.type, ControllerParams::Type::kDobIBS);
  // Derived defaults follow the merged plant.
  EXPECT_EQ(s.controller.model.mass.value_or(0.0), 2.0);
  EXPECT_EQ(s.controller.backstepping().initial_thrust.value_or(0.0), 2.0 * 9.81);
  // `base` itself is not a scenario key and is gone from the tree.
  EXPECT_FALSE(load_tree(c).find("base"));
}

TEST_F(ConfigTempDir, BaseListMergesInOrder) {
  write("x.yaml", paper_base() + "duration: 30\nmetrics: {window_start: 5}\n");
  write("y.yaml", "duration: 40\nseed: 7\n");
  const std::string f = write("f.yaml", "base: [x.yaml, y.yaml]\nseed: 9\n");
  const Scenario s = load_scenario(f);
  EXPECT_EQ(s.duration, 40.0);
  EXPECT_EQ(s.seed, 9u);
  EXPECT_EQ(s.metrics.window_start, 5.0);
}

TEST_F(ConfigTempDir, SectionGivenAsAFileName) {
  write("parts/heavy.yaml",
        "mass: 2.5\ninertia: [0.04, 0.05, 0.06]\ngravity: 9.8\narm_length: 0.2\n");
  write("parts/gusty.yaml", "model: constant\nmean: [1, 2, 0]\n");
  const std::string f =
      write("f.yaml", paper_base() + "vehicle: parts/heavy.yaml\nwind: parts/gusty.yaml\n");
  const Scenario s = load_scenario(f);
  EXPECT_EQ(s.vehicle.mass, 2.5);
  EXPECT_EQ(s.vehicle.inertia, Vec3(0.04, 0.05, 0.06));
  EXPECT_EQ(s.vehicle.gravity, 9.8);
  EXPECT_EQ(s.vehicle.arm_length, 0.2);
  EXPECT_EQ(s.wind.model, WindParams::Model::kConstant);
  EXPECT_EQ(s.wind.mean, Vec3(1, 2, 0));
  // constant is another model than the paper's ou: its keys (sigma, time_constant) are dropped.
  EXPECT_TRUE(std::holds_alternative<SteadyWind>(s.wind.params));
  EXPECT_EQ(s.wind.step, 0.004);  // a common key: the paper's, merged under the file's keys
}

TEST_F(ConfigTempDir, TypeChangeReplacesTheTrajectory) {
  write("fig.yaml", paper_base() + "trajectory: {A: 2.5}\n");
  const std::string same =
      write("same.yaml", "base: fig.yaml\ntrajectory: {type: figure8, B: 0.5}\n");
  const std::string circle =
      write("circle.yaml", "base: fig.yaml\ntrajectory: {type: circle, radius: 2}\n");
  const std::string hover = write("hover.yaml", "base: fig.yaml\ntrajectory:\n  type: hover\n");

  const Scenario s1 = load_scenario(same);
  ASSERT_TRUE(std::holds_alternative<Figure8Params>(s1.trajectory));
  EXPECT_EQ(std::get<Figure8Params>(s1.trajectory).A, 2.5);  // inherited
  EXPECT_EQ(std::get<Figure8Params>(s1.trajectory).B, 0.5);  // overridden
  EXPECT_EQ(std::get<Figure8Params>(s1.trajectory).period_start, 20.0);

  const Scenario s2 = load_scenario(circle);
  ASSERT_TRUE(std::holds_alternative<CircleParams>(s2.trajectory));
  const auto& c = std::get<CircleParams>(s2.trajectory);
  EXPECT_EQ(c.radius, 2.0);
  EXPECT_EQ(c.center, CircleParams{}.center);  // not the figure-8's center
  EXPECT_EQ(c.period, CircleParams{}.period);

  const Scenario s3 = load_scenario(hover);
  ASSERT_TRUE(std::holds_alternative<HoverParams>(s3.trajectory));
  EXPECT_EQ(std::get<HoverParams>(s3.trajectory).position, HoverParams{}.position);
}

// ---------------------------------------------------------------------------------------------
// --set overrides
// ---------------------------------------------------------------------------------------------

TEST(ConfigOverride, CreatesAndOverridesKeys) {
  ConfigNode t = parse_yaml("duration: 10\ncontroller: {rate: 250, gains: {k1: 4}}\n", "t.yaml");
  apply_override(t, "duration=20");
  apply_override(t, "controller.gains.k2=3");          // new key in an existing section
  apply_override(t, "vehicle.mass=2");                 // new section
  apply_override(t, "controller={mode: continuous}");  // a mapping merges
  apply_override(t, "name=a=b");                       // the value may contain '='
  EXPECT_EQ(t.find("duration")->scalar, "20");
  EXPECT_EQ(t.find("duration")->file, "--set duration");
  const ConfigNode* c = t.find("controller");
  EXPECT_EQ(c->find("gains")->find("k1")->scalar, "4");
  EXPECT_EQ(c->find("gains")->find("k2")->scalar, "3");
  EXPECT_EQ(c->find("rate")->scalar, "250");
  EXPECT_EQ(c->find("mode")->scalar, "continuous");
  ASSERT_TRUE(t.find("vehicle") && t.find("vehicle")->find("mass"));
  EXPECT_EQ(t.find("vehicle")->find("mass")->scalar, "2");
  EXPECT_EQ(t.find("name")->scalar, "a=b");
  apply_override(t, "controller.gains.k1=[1, 2]");  // any YAML value
  EXPECT_EQ(c->find("gains")->find("k1")->kind, ConfigNode::Kind::kSeq);
}

TEST(ConfigOverride, MalformedAssignmentsThrow) {
  for (const char* bad : {"nokey", "a..b=1", "=1", ".a=1", "duration=[1,", "name.x=1"}) {
    SCOPED_TRACE(bad);
    ConfigNode t = parse_yaml("duration: 10\nname: x\n", "t.yaml");
    const std::string msg = config_error([&] { apply_override(t, bad); });
    EXPECT_FALSE(msg.empty());
  }
  ConfigNode t = parse_yaml("name: x\n", "t.yaml");
  expect_contains(config_error([&] { apply_override(t, "nokey"); }),
                  {"nokey", "expected key.path=value"});
  expect_contains(config_error([&] { apply_override(t, "a..b=1"); }), {"a..b", "empty key"});
  expect_contains(config_error([&] { apply_override(t, "name.x=1"); }),
                  {"'name' is not a section"});
}

// Known loader bug (set_path splits with std::getline, which drops a trailing empty field):
// "duration.=5" sets `duration` silently. Enable once the path parser rejects it.
TEST(ConfigOverride, TrailingDotIsRejected) {
  ConfigNode t = parse_yaml("duration: 10\n", "t.yaml");
  expect_contains(config_error([&] { apply_override(t, "duration.=5"); }), {"empty key"});
}

TEST(ConfigOverride, OverridesAreCheckedLikeTheFile) {
  const std::string paper = kPaper.string();
  const Scenario s =
      load_scenario(paper, {"duration=5", "metrics.window_start=1", "vehicle.mass=2",
                            "trajectory={type: hover, position: [0, 0, -2]}", "seed=42"});
  EXPECT_EQ(s.duration, 5.0);
  EXPECT_EQ(s.vehicle.mass, 2.0);
  EXPECT_EQ(s.controller.model.mass.value_or(0.0), 2.0);  // derived from the overridden plant
  EXPECT_EQ(s.seed, 42u);
  ASSERT_TRUE(std::holds_alternative<HoverParams>(s.trajectory));
  EXPECT_EQ(std::get<HoverParams>(s.trajectory).position, Vec3(0, 0, -2));

  expect_contains(
      config_error([&] { load_scenario(paper, {"vehicle.mass=-1"}); }),
      {"--set vehicle.mass", "vehicle.mass: expected a number in [0.001, 10000], got '-1'"});
  expect_contains(config_error([&] { load_scenario(paper, {"vehicle.colour=red"}); }),
                  {"unknown key 'vehicle.colour'"});
  expect_contains(config_error([&] { load_scenario(paper, {"duration=10"}); }),
                  {"metrics.window_start", "expected a time before the end of the run"});
}

TEST(ConfigCheck, ScenarioBuiltInCodeIsCheckedToo) {
  Scenario s;  // the bundled defaults pass
  EXPECT_NO_THROW(check_scenario(s));
  s.duration = 5.0;  // before the default metrics window start
  expect_contains(config_error([&] { check_scenario(s); }),
                  {"metrics.window_start", "expected a time before the end of the run"});
  Scenario t;
  t.sensors.position.rate = 0.0;
  t.sensors.position.noise_std = Vec3::Constant(0.1);
  expect_contains(config_error([&] { check_scenario(t); }), {"sensors.position.rate"});
}

TEST(ConfigSchema, SectionsAndVariantsComeFromOneTable) {
  const auto& sections = scenario_sections();
  const std::vector<std::string> expected = {
      "vehicle", "actuator",   "disturbance", "wind",   "sensors", "controller", "trajectory",
      "initial", "integrator", "output",      "limits", "metrics", "sitl"};
  EXPECT_EQ(sections, expected);
  ASSERT_NE(find_choice_section("trajectory"), nullptr);
  EXPECT_EQ(find_choice_section("trajectory")->default_tag, "figure8");
  EXPECT_EQ(find_choice_section("vehicle"), nullptr);
  // The loader's controller names are the registry's, in its order.
  ASSERT_EQ(controller_type_names().size(), controller_registry().size());
  for (size_t i = 0; i < controller_registry().size(); ++i)
    EXPECT_STREQ(controller_type_names()[i].first, controller_registry()[i].name);
}

TEST(ConfigOverride, DefaultAndWithOverrides) {
  const Scenario d = default_scenario({"controller.type=bs", "vehicle.mass=2"});
  EXPECT_EQ(d.controller.type, ControllerParams::Type::kBS);
  EXPECT_EQ(d.controller.model.mass.value_or(0.0), 2.0);
  EXPECT_EQ(d.controller.backstepping().initial_thrust.value_or(0.0), 2.0 * 9.81);
  // with_overrides on a built-in (unresolved) scenario, as `verify` uses it. (On an already
  // resolved scenario the derived defaults, e.g. metrics.window_end, are frozen by the dump.)
  const Scenario w =
      with_overrides(Scenario{}, {"duration=30", "controller.gains.k_df=1", "vehicle.mass=2"});
  EXPECT_EQ(w.duration, 30.0);
  EXPECT_EQ(w.metrics.window_end.value_or(0.0), 30.0);
  EXPECT_EQ(w.controller.backstepping().gains.k_df, 1.0);
  EXPECT_EQ(w.controller.backstepping().gains.k1, 4.0);
  EXPECT_EQ(w.controller.model.mass.value_or(0.0), 2.0);
  expect_contains(config_error([] { with_overrides(Scenario{}, {"duration=0"}); }),
                  {"duration: expected a number in [0.001, 100000], got '0'"});
  expect_contains(config_error([] { default_scenario({"controller.gains.k5=0"}); }),
                  {"controller.gains.k5: expected a positive number, got '0'"});
}

// ---------------------------------------------------------------------------------------------
// Error messages: file, line, key path, expected text, value found
// ---------------------------------------------------------------------------------------------

TEST_F(ConfigTempDir, WrongTypeNamesFileLineKeyAndValue) {
  const std::string f = write("bad_type.yaml", paper_base() + "vehicle:\n  mass: heavy\n");
  expect_contains(config_error([&] { load_scenario(f); }),
                  {"bad_type.yaml:3:9: ", "vehicle.mass: ", "expected a number in [0.001, 10000]",
                   ", got 'heavy'"});
}

TEST_F(ConfigTempDir, VectorLengthNamesTheList) {
  const std::string f = write("short.yaml", paper_base() + "initial: {position: [1, 2]}\n");
  expect_contains(
      config_error([&] { load_scenario(f); }),
      {"short.yaml:2:", "initial.position", "expected a list of 3 numbers", "got a list of 2"});
  const std::string g =
      write("elem.yaml", paper_base() + "vehicle:\n  inertia: [0.03, 0.03, -1]\n");
  expect_contains(
      config_error([&] { load_scenario(g); }),
      {"elem.yaml:3:", "vehicle.inertia[2]", "expected a number in [1e-07, 10000]", "got '-1'"});
}

TEST_F(ConfigTempDir, NonFiniteValuesAreRejected) {
  for (const char* v : {".nan", "nan", "NaN", ".inf", "-.inf", "inf", "-inf", "infinity"}) {
    SCOPED_TRACE(v);
    const std::string f = write("nf.yaml", paper_base() + "controller: {gains: {k4: " + v + "}}\n");
    expect_contains(config_error([&] { load_scenario(f); }),
                    {"nf.yaml:2:", "controller.gains.k4", "expected a finite number",
                     std::string("got '") + v + "'"});
  }
}

TEST_F(ConfigTempDir, UnknownKeySuggestsTheNearestKnownKey) {
  const std::string f = write("typo.yaml", paper_base() + "controller:\n  gains:\n    k_fd: 1\n");
  expect_contains(config_error([&] { load_scenario(f); }),
                  {"typo.yaml:4:", "unknown key 'controller.gains.k_fd'", "(did you mean 'k_df'?)",
                   "expected one of: k1, k2, k3, k4, k5, k_df"});
  const std::string g = write("top.yaml", paper_base() + "metricz: {window_start: 1}\n");
  expect_contains(config_error([&] { load_scenario(g); }),
                  {"top.yaml:2:", "unknown key 'metricz'", "(did you mean 'metrics'?)"});
}

TEST_F(ConfigTempDir, CrossFieldErrorsPointAtTheOffendingKey) {
  const std::string f =
      write("window.yaml",
            paper_base() + "duration: 30\nmetrics:\n  window_start: 10\n  window_end: 31\n");
  expect_contains(
      config_error([&] { load_scenario(f); }),
      {"window.yaml:5:", "metrics.window_end", "expected a time within the run", "duration 30"});
  const std::string g = write("sensor.yaml", paper_base() + "sensors:\n  velocity: {rate: 0}\n");
  expect_contains(config_error([&] { load_scenario(g); }),
                  {"sensor.yaml:3:", "sensors.velocity.rate", "expected a positive sample rate"});
}

TEST_F(ConfigTempDir, ErrorsInheritedFromABaseNameTheBase) {
  write("parent.yaml", paper_base() + "# comment\ncontroller: {gains: {k3: -2}}\n");
  const std::string f = write("child.yaml", "base: parent.yaml\nduration: 30\n");
  expect_contains(config_error([&] { load_scenario(f); }),
                  {"parent.yaml:3:", "controller.gains.k3: expected a positive number, got '-2'"});
  // ... and a section file names the section file, with the section's key path.
  write("veh/bad.yaml", "mass: 1.6\ninertia: [0.03, 0.03, 0.05]\nwingspan: 2\n");
  const std::string g = write("uses_veh.yaml", paper_base() + "vehicle: veh/bad.yaml\n");
  expect_contains(config_error([&] { load_scenario(g); }),
                  {"bad.yaml:3:", "unknown key 'vehicle.wingspan'"});
}

TEST_F(ConfigTempDir, YamlSyntaxErrorsAndDuplicates) {
  const std::string f =
      write("syntax.yaml", paper_base() + "duration: 30\nwind: {mean: [0, 1, 0}\n");
  expect_contains(config_error([&] { load_scenario(f); }), {"syntax.yaml:3:", "YAML syntax error"});
  const std::string g = write("dup.yaml", paper_base() + "seed: 1\nseed: 2\n");
  expect_contains(config_error([&] { load_scenario(g); }),
                  {"dup.yaml:3:1: ", "duplicate key 'seed'"});
  expect_contains(config_error([] { parse_yaml("a: [1, 2\n", "inline.yaml"); }),
                  {"inline.yaml:", "YAML syntax error"});
}

TEST_F(ConfigTempDir, FileLevelErrors) {
  const std::string empty = write("empty.yaml", "");
  expect_contains(config_error([&] { load_scenario(empty); }), {"empty.yaml", "file is empty"});
  const std::string list = write("list.yaml", "- a\n- b\n");
  expect_contains(config_error([&] { load_scenario(list); }),
                  {"list.yaml:1:1: ", "expected a YAML mapping at the top of the file"});
  const std::string missing = write("missing.yaml", "base: nowhere.yaml\n");
  expect_contains(config_error([&] { load_scenario(missing); }), {"nowhere.yaml", "no such file"});
  expect_contains(config_error([&] { load_scenario((dir_ / "absent.yaml").string()); }),
                  {"absent.yaml", "no such file"});
  write("loop1.yaml", "base: loop2.yaml\n");
  const std::string loop2 = write("loop2.yaml", "base: loop1.yaml\n");
  expect_contains(config_error([&] { load_scenario(loop2); }),
                  {"circular include", "loop1.yaml", "loop2.yaml"});
  const std::string self = write("self.yaml", "base: self.yaml\nduration: 3\n");
  expect_contains(config_error([&] { load_scenario(self); }), {"self.yaml", "circular include"});
}

TEST_F(ConfigTempDir, BadChoicesListTheAlternatives) {
  const std::string f = write("method.yaml", paper_base() + "integrator: {method: rk45}\n");
  expect_contains(
      config_error([&] { load_scenario(f); }),
      {"method.yaml:2:", "integrator.method", "expected one of adams, bdf", "got 'rk45'"});
  const std::string g = write("traj.yaml", paper_base() + "trajectory: {type: spiral}\n");
  expect_contains(
      config_error([&] { load_scenario(g); }),
      {"traj.yaml:2:", "trajectory.type",
       "expected one of figure8, hover, circle, min_snap, csv, lissajous, step", "got 'spiral'"});
}

TEST_F(ConfigTempDir, TheSameFileLoadsTwiceWithoutACycle) {
  // A diamond (two bases sharing one grandparent) is not a cycle.
  write("root.yaml", paper_base() + "duration: 30\nmetrics: {window_start: 5}\n");
  write("left.yaml", "base: root.yaml\nseed: 3\n");
  write("right.yaml", "base: root.yaml\nname: right\n");
  const std::string f = write("diamond.yaml", "base: [left.yaml, right.yaml]\n");
  Scenario s;
  ASSERT_NO_THROW(s = load_scenario(f));
  // Each base is resolved whole before the merge, so the later base's inherited seed (the
  // paper's 1, via root) overrides the earlier base's own seed.
  EXPECT_EQ(s.seed, 1u);
  EXPECT_EQ(s.name, "right");
  EXPECT_EQ(s.duration, 30.0);
  EXPECT_EQ(s.metrics.window_start, 5.0);
}

// ---------------------------------------------------------------------------------------------
// The controller's tagged choice (controller.type selects the law's keys)
// ---------------------------------------------------------------------------------------------

namespace {
/// The keys of the dumped controller section of a scenario, in order.
std::vector<std::string> dumped_controller_keys(const Scenario& s) {
  const ConfigNode t = parse_yaml(dump_scenario(s), "dump");
  std::vector<std::string> keys;
  for (const auto& [k, v] : t.find("controller")->map) keys.push_back(k);
  return keys;
}
}  // namespace

TEST(ConfigController, DumpShowsOnlyTheChosenLawAndRoundTripsForEveryLaw) {
  const std::vector<std::string> loop = {"type",           "mode",       "rate",
                                         "discretisation", "loop_rates", "model"};
  for (const ControllerEntry& e : controller_registry()) {
    SCOPED_TRACE(e.name);
    std::vector<std::string> set = {std::string("controller.type=") + e.name};
    if (e.type == ControllerParams::Type::kPlugin)  // a plug-in needs its library
      set.push_back("controller.plugin.library=" + std::string(DOBIBS_TEST_PLUGIN_DIR) +
                    "/libplugin_pd.so");
    const Scenario s = default_scenario(set);
    EXPECT_EQ(s.controller.type, e.type);
    EXPECT_EQ(s.controller.law.index(), e.law().index());
    std::vector<std::string> expected = loop;
    if (std::holds_alternative<BacksteppingParams>(s.controller.law))
      expected.insert(expected.end(), {"gains", "clamps", "yaw", "initial_thrust", "min_thrust"});
    else
      expected.push_back(e.section);
    EXPECT_EQ(dumped_controller_keys(s), expected);
    // dump -> load -> dump is a fixed point, and the loaded scenario is the same law.
    const std::string once = dump_scenario(s);
    const Scenario back = scenario_from_tree(parse_yaml(once, "dump"));
    EXPECT_EQ(back.controller.type, e.type);
    EXPECT_EQ(dump_scenario(back), once);
  }
}

TEST_F(ConfigTempDir, KeysOfAnotherLawAreRefusedNamingTheKeyAndItsLaw) {
  // One file: the backstepping gains with type se3.
  const std::string se3 =
      write("se3.yaml", paper_base() + "controller:\n  type: se3\n  se3: {k_x: [20, 20, 20]}\n");
  EXPECT_NO_THROW(load_scenario(se3));  // the base's gains are dropped with the type switch
  expect_contains(
      config_error([&] { load_scenario(se3, {"controller.gains.k1=3"}); }),
      {"controller.gains: a key of the backstepping laws (controller.type bs, dob_bs, ibs, "
       "dob_ibs), not of controller.type se3 (the SE(3) law)",
       "expected one of", "se3"});
  const std::string both = write("both.yaml", "controller:\n  type: se3\n  min_thrust: 1\n");
  expect_contains(config_error([&] { load_scenario(both); }),
                  {"both.yaml:3:", "controller.min_thrust: a key of the backstepping laws"});
  // A baseline's section with a backstepping type, and one baseline's with the other's.
  const std::string px4_in_bs =
      write("px4bs.yaml", "controller:\n  type: ibs\n  px4: {MPC_XY_P: 1}\n");
  expect_contains(config_error([&] { load_scenario(px4_in_bs); }),
                  {"px4bs.yaml:3:",
                   "controller.px4: a key of the PX4-style cascade (controller.type px4), "
                   "not of controller.type ibs"});
  const std::string se3_in_px4 =
      write("se3px4.yaml", "controller:\n  type: px4\n  se3: {k_x: [1, 1, 1]}\n");
  expect_contains(config_error([&] { load_scenario(se3_in_px4); }),
                  {"controller.se3: a key of the SE(3) law (controller.type se3)"});
  // Within the backstepping family every key stays: bs keeps the file's gains.
  const Scenario bs =
      load_scenario(kPaper.string(), {"controller.type=bs", "controller.gains.k1=3"});
  EXPECT_EQ(bs.controller.backstepping().gains.k1, 3.0);
}

TEST_F(ConfigTempDir, SwitchingTheLawDropsTheOldLawsKeysOnly) {
  // base: paper (gains, rate 250) -> se3 with its own gain; the loop's rate is inherited, the
  // base's backstepping keys are gone, and back to dob_ibs the se3 keys are gone.
  write("a.yaml", paper_base() + "controller: {rate: 500, gains: {k1: 3}}\n");
  const std::string b =
      write("b.yaml", "base: a.yaml\ncontroller: {type: se3, se3: {k_v: [7, 7, 7]}}\n");
  const Scenario s = load_scenario(b);
  ASSERT_TRUE(std::holds_alternative<Se3Params>(s.controller.law));
  EXPECT_EQ(s.controller.rate, 500.0);
  EXPECT_EQ(s.controller.se3().k_v, Vec3::Constant(7.0));
  EXPECT_EQ(s.controller.se3().k_x, Se3Params{}.k_x);
  const Scenario back = load_scenario(b, {"controller.type=dob_ibs"});
  EXPECT_EQ(back.controller.backstepping().gains.k1, 4.0);  // the defaults: a.yaml's k1 was dropped
  EXPECT_EQ(back.controller.rate, 500.0);
  // The in-code form: select() keeps the law within a family and resets it across families.
  ControllerParams p;
  p.backstepping().gains.k1 = 2.0;
  p.select(ControllerParams::Type::kBS);
  EXPECT_EQ(p.backstepping().gains.k1, 2.0);
  p.select(ControllerParams::Type::kSE3);
  EXPECT_TRUE(std::holds_alternative<Se3Params>(p.law));
  ControllerParams wrong;
  wrong.type = ControllerParams::Type::kPX4;  // law left backstepping: a programming error
  EXPECT_THROW(make_controller(wrong, VehicleParams{}), std::logic_error);
}

TEST(ConfigActuator, AllocationKeyAndItsChecks) {
  EXPECT_EQ(default_scenario().actuator.allocation, ActuatorParams::Allocation::kClip);
  EXPECT_EQ(default_scenario({"actuator.allocation=thrust_priority"}).actuator.allocation,
            ActuatorParams::Allocation::kThrustPriority);
  expect_contains(config_error([] { default_scenario({"actuator.allocation=priority"}); }),
                  {"actuator.allocation: expected one of clip, thrust_priority, got 'priority'"});
  expect_contains(
      config_error([] {
        default_scenario({"actuator.allocation=thrust_priority", "actuator.model=ideal"});
      }),
      {"actuator.allocation: an allocation applies to rotors"});
}

// limits.max_work (docs/configuration.md, "Limits on input"): the estimate's terms counted by
// hand for a 100 s run, and the check that names the dominant key. Weights: a stop time that
// forces a solver restart 85 units (200 in continuous mode), on top of its own cost (wind step
// 1, sensor sample 1, controller tick 15); a traced output sample 115; a forced solver step 55.
TEST(WorkLimit, EstimateCountsEachKindOfEvent) {
  Scenario s = default_scenario();
  s.duration = 100.0;
  s.wind.select(WindParams::Model::kOrnsteinUhlenbeck);
  s.wind.step = 0.01;              // 10 000 wind steps, 1 + 85 (10 ms is not on the 4 ms grid)
  s.sensors.position.rate = 50.0;  // 5 000 samples, 1 (every 20 ms: on the ticks' grid)
  s.sensors.velocity.rate = 0.0;
  s.sensors.velocity.noise_std.setZero();
  s.sensors.velocity.delay = 0.0;
  s.sensors.attitude = s.sensors.velocity;
  s.sensors.body_rate = s.sensors.velocity;
  s.controller.mode = ControllerParams::Mode::kSampled;
  s.controller.rate = 250.0;    // 25 000 ticks, 15 + 85
  s.output.rate = 100.0;        // 10 000 samples x 115
  s.integrator.max_step = 0.0;  // no forced solver steps
  double total = 0.0, restarts = 0.0;
  for (const auto& t : work_estimate(s)) total += t.work(), restarts += t.count * t.restarts;
  EXPECT_DOUBLE_EQ(total, 10000.0 * 86 + 5000.0 + 25000.0 * 100 + 10000.0 * 115);
  EXPECT_DOUBLE_EQ(restarts, 35000.0);
  s.integrator.max_step = 0.001;                            // + 100 000 steps x 55
  s.controller.mode = ControllerParams::Mode::kContinuous;  // - the ticks; restarts 200
  s.sensors.position.delay = 0.04;  // visibility instants every 20 ms from 40 ms: wind's grid
  total = 0.0;
  for (const auto& t : work_estimate(s)) total += t.work();
  EXPECT_DOUBLE_EQ(total, 10000.0 * 201 + 5000.0 + 10000.0 * 115 + 100000.0 * 55);
}

// The estimate's restarts against the simulator's count (SolverStats::restarts): the stops that
// share a grid are charged once; the replica's take-off hover before t = 0 is part of the run.
// Off-grid streams are charged in full, so the estimate may exceed the count a little (the
// replica's output clock sometimes ticks on a simulator step), never fall short of it.
TEST(WorkLimit, EstimatedRestartsMatchTheSimulator) {
  const std::string sitl = std::string(DOBIBS_SOURCE_DIR) + "/configs/sitl/2019.yaml";
  const std::vector<std::pair<const char*, Scenario>> runs = {
      {"paper", default_scenario({"duration=5", "metrics.window_start=1"})},
      {"wind 3.7 ms",
       default_scenario({"duration=5", "metrics.window_start=1", "wind.step=0.0037"})},
      {"continuous, delays",
       default_scenario({"duration=5", "metrics.window_start=1", "controller.mode=continuous"})},
      {"SITL", load_scenario(sitl, {"duration=5", "metrics.window_start=1"})},
      {"SITL take-off, 5 s hover",
       load_scenario(sitl, {"duration=1", "metrics.window_start=0.5", "sitl.procedure.enabled=true",
                            "sitl.procedure.hover_duration=5"})}};
  for (const auto& [name, s] : runs) {
    double est = 0.0;
    for (const auto& t : work_estimate(s)) est += t.count * t.restarts;
    const RunResult r = simulate(s);
    ASSERT_EQ(r.status, RunStatus::kOk) << name;
    const double measured = static_cast<double>(r.stats.restarts);
    EXPECT_GE(est, 0.99 * measured - 2.0) << name;
    EXPECT_LE(est, 1.05 * measured + 2.0) << name;
  }
}

TEST(WorkLimit, CheckNamesTheDominantKeyAndTheOverride) {
  Scenario s = default_scenario();
  s.duration = 1000.0;
  s.output.rate = 1000.0;  // 1e6 samples x 100 = 1e8: dominant
  s.limits.max_work = 1e7;
  try {
    check_scenario(s);
    ADD_FAILURE() << "a run above limits.max_work was accepted";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("output.rate: ", 0), 0u) << m;
    EXPECT_NE(m.find("above limits.max_work = 1e+07"), std::string::npos) << m;
    EXPECT_NE(m.find("--set limits.max_work="), std::string::npos) << m;
  }
  s.limits.max_work = 1e9;
  EXPECT_NO_THROW(check_scenario(s));
  // The bundled scenario is well inside the default.
  double total = 0.0;
  for (const auto& t : work_estimate(default_scenario())) total += t.work();
  EXPECT_LT(total, 1e7);
  EXPECT_GT(total, 1e5);
}

TEST(Rk4Guard, RejectsAStepBeyondTheStabilityLimitOfTheRotorLag) {
  // RK4 is stable on the negative real axis for h |lambda| <= 2.785; the rotor lag has
  // lambda = -1 / tau_m. The paper scenario's longest step is its 4 ms stop interval (250 Hz
  // ticks, wind steps and attitude samples), so the limit tau_m = 4 ms / 2.785 = 1.43627 ms
  // separates accepted from rejected.
  auto with = [](std::vector<std::string> extra) {
    extra.insert(extra.begin(), "integrator.method=rk4");
    return load_scenario(kPaper.string(), extra);
  };
  EXPECT_EQ(with({}).integrator.method, IntegratorParams::Method::kRk4);  // tau_m = 5 ms
  EXPECT_NO_THROW(with({"actuator.time_constant=0.001437"}));
  expect_contains(config_error([&] { with({"actuator.time_constant=0.001436"}); }),
                  {"integrator.max_step", "expected a step of at most 0.0", "rk4",
                   "2.785 / |lambda|", "rotor lag", "got a longest step of 0.004 s"});
  // A shorter max_step makes it stable again (limit 2.785 ms at tau_m = 1 ms).
  EXPECT_NO_THROW(with({"actuator.time_constant=0.001", "integrator.max_step=0.0027"}));
  expect_contains(config_error([&] {
                    with({"actuator.time_constant=0.001", "integrator.max_step=0.0028"});
                  }),
                  {"integrator.max_step", "0.002785", "got a longest step of 0.0028 s"});
  // The other methods have error control: no such limit.
  EXPECT_NO_THROW(load_scenario(kPaper.string(), {"actuator.time_constant=0.001436"}));
}

// The never-clobber registry (input_files.cpp) must not take a new file for an input that was
// read and deleted when the system gives the new file the input's inode (in one long-lived
// process, e.g. the whole gtest binary under the sanitizers). The input's own file stays refused.
TEST_F(ConfigTempDir, AnInputsReusedInodeIsNotTakenForTheInput) {
  const std::string kept = write("kept.yaml", "duration: 1\n");
  read_text_file(kept);
  EXPECT_THROW(check_replaceable_output(kept), ConfigError);  // the input itself: refused
  const std::string gone = write("gone.yaml", "duration: 2\n");
  read_text_file(gone);
  struct stat before {};
  ASSERT_EQ(::stat(gone.c_str(), &before), 0);
  fs::remove(gone);
  // Create files until one gets the deleted input's inode (tmpfs and ext4 reuse it at once).
  std::string reused;
  for (int i = 0; i < 200 && reused.empty(); ++i) {
    const std::string p = write("new" + std::to_string(i) + ".yaml", "x: 1\n");
    struct stat st {};
    ASSERT_EQ(::stat(p.c_str(), &st), 0);
    if (st.st_ino == before.st_ino && st.st_dev == before.st_dev) reused = p;
  }
  if (reused.empty()) GTEST_SKIP() << "the file system did not reuse the inode in 200 files";
  EXPECT_NO_THROW(check_replaceable_output(reused)) << reused << " has the deleted input's inode";
}

// ---------------------------------------------------------------------------------------------
// "One of N" sections: one rule for every section whose tag selects a variant alternative
// (config.hpp, ChoiceSection)
// ---------------------------------------------------------------------------------------------

namespace {

/// The node at a dotted path of the dump of `s`, as one-line YAML; "" when absent.
std::string dumped(const Scenario& s, const std::string& dotted) {
  const ConfigNode t = parse_yaml(dump_scenario(s), "dump");
  const ConfigNode* n = &t;
  std::stringstream parts(dotted);
  for (std::string k; n && std::getline(parts, k, '.');) n = n->find(k);
  return n ? emit_node_flow(*n) : "";
}

/// One choice section, a base that sets a key of its alternative and a common key, a tag of
/// another alternative with a key of its own, and another tag of the base's alternative.
struct ChoiceCase {
  const char* section;
  const char* tag;
  const char* base;     // the section's mapping in the base file
  const char* old_key;  // a key of the base's alternative, and its value there
  const char* old_value;
  const char* common_key;  // a common key set by the base (or nullptr), and its value
  const char* common_value;
  const char* other_tag;  // selects another alternative, whose key new_key = new_value
  const char* new_key;
  const char* new_value;
  const char* same_tag;  // selects the base's alternative
  std::string key(const char* k) const { return std::string(section) + "." + k; }
  std::string set(const char* k, const char* v) const { return key(k) + "=" + v; }
};

const ChoiceCase kChoiceCases[] = {
    {"controller", "type", "{rate: 500, gains: {k1: 3}}", "gains.k1", "3", "rate", "500", "se3",
     "se3.k_v", "[7, 7, 7]", "bs"},
    {"wind", "model", "{model: ou, mean: [0, -3, 0], sigma: [1, 2, 0]}", "sigma", "[1, 2, 0]",
     "mean", "[0, -3, 0]", "dryden", "turbulence.severity", "moderate", "jmavsim"},
    {"disturbance", "model",
     "{model: linear_drag, linear_coefficient: 0.05, aero: {rotor_drag: 0.01}}",
     "linear_coefficient", "0.05", "aero.rotor_drag", "0.01", "quadratic_drag",
     "quadratic_coefficient", "0.02", "linear_drag"},
    {"trajectory", "type", "{type: figure8, A: 2.5}", "A", "2.5", nullptr, nullptr, "circle",
     "radius", "2", "figure8"},
};

/// The other alternative is in force: the old key is gone (loading would refuse it otherwise),
/// the common key is the base's, the new alternative starts from its defaults.
void expect_switched(const Scenario& s, const ChoiceCase& c) {
  EXPECT_EQ(dumped(s, c.key(c.tag)), c.other_tag);
  EXPECT_EQ(dumped(s, c.key(c.old_key)), "");
  if (c.common_key) {
    EXPECT_EQ(dumped(s, c.key(c.common_key)), c.common_value);
  }
}
/// The same alternative under another tag: every key of the base is kept.
void expect_kept(const Scenario& s, const ChoiceCase& c) {
  EXPECT_EQ(dumped(s, c.key(c.tag)), c.same_tag);
  EXPECT_EQ(dumped(s, c.key(c.old_key)), c.old_value);
  if (c.common_key) {
    EXPECT_EQ(dumped(s, c.key(c.common_key)), c.common_value);
  }
}

}  // namespace

TEST(ConfigChoice, TheChoiceSectionsComeFromTheSchema) {
  std::vector<std::string> paths;
  for (const auto& c : choice_sections()) paths.push_back(c.path);
  EXPECT_EQ(paths, (std::vector<std::string>{"disturbance", "wind", "controller", "trajectory"}));
  const ChoiceSection* w = find_choice_section("wind");
  ASSERT_TRUE(w);
  EXPECT_EQ(w->tag, "model");
  EXPECT_EQ(w->default_tag, "ou");
  EXPECT_EQ(w->common, (std::vector<std::string>{"model", "mean", "step"}));
  EXPECT_EQ(w->alternative("ou"), w->alternative("jmavsim"));
  EXPECT_EQ(w->alternative("dryden"), w->alternative("von_karman"));
  EXPECT_NE(w->alternative("ou"), w->alternative("dryden"));
  EXPECT_EQ(w->alternative("none"), w->alternative("constant"));
  EXPECT_FALSE(w->alternative("kaimal"));
  EXPECT_EQ(w->alternative_keys.at(*w->alternative("gust")), std::vector<std::string>{"gust"});
  EXPECT_EQ(
      find_choice_section("controller")->common,
      (std::vector<std::string>{"type", "mode", "rate", "discretisation", "loop_rates", "model"}));
  EXPECT_EQ(find_choice_section("disturbance")->common,
            (std::vector<std::string>{"model", "aero"}));
  EXPECT_EQ(find_choice_section("trajectory")->common, std::vector<std::string>{"type"});
}

TEST_F(ConfigTempDir, EveryRouteDropsTheOldAlternativesKeysByTheSameRule) {
  for (const ChoiceCase& c : kChoiceCases) {
    SCOPED_TRACE(c.section);
    const std::string name = c.section;
    const std::string base = write(name + "_base.yaml", paper_base() + name + ": " + c.base + "\n");
    const Scenario b = load_scenario(base);  // the base itself: its alternative with both keys
    EXPECT_EQ(dumped(b, c.key(c.old_key)), c.old_value);
    const std::string other_map = name + ": {" + c.tag + ": " + c.other_tag + "}";
    const std::string same_map = name + ": {" + c.tag + ": " + c.same_tag + "}";

    // base: a file on top of the base with another tag, or another tag of the same alternative.
    expect_switched(load_scenario(write(name + "_other.yaml", "base: " + base + "\n" + other_map)),
                    c);
    expect_kept(load_scenario(write(name + "_same.yaml", "base: " + base + "\n" + same_map)), c);

    // --set of the tag, also after a key of the new alternative in the same batch (a batch's
    // tags are applied first), of the section's mapping, and of a tag of the same alternative.
    const Scenario s1 =
        load_scenario(base, {c.set(c.new_key, c.new_value), c.set(c.tag, c.other_tag)});
    expect_switched(s1, c);
    EXPECT_EQ(dumped(s1, c.key(c.new_key)), c.new_value);
    expect_switched(load_scenario(base, {name + "={" + c.tag + ": " + c.other_tag + "}"}), c);
    expect_kept(load_scenario(base, {c.set(c.tag, c.same_tag)}), c);
    // A key of the old alternative with the new tag in the same batch: refused by name.
    const std::string old_first =
        std::string(c.old_key).substr(0, std::string(c.old_key).find('.'));
    expect_contains(
        config_error([&] {
          load_scenario(base, {c.set(c.tag, c.other_tag), c.set(c.old_key, c.old_value)});
        }),
        {"--set " + c.key(c.old_key) + ": " + c.key(old_first.c_str()) + ": a key of ",
         "not of " + c.key(c.tag) + " " + c.other_tag,
         "only the chosen alternative's keys are read; expected one of: "});

    // A sweep: the scenario's set:, a grid axis of the tag, per_controller of the tag (and
    // controllers: for the controller section, whose tag a sweep sets itself).
    const bool ctl = name == "controller";
    const std::string sweep = write(
        name + "_sweep.yaml",
        "controllers: " +
            (ctl ? "[dob_ibs, " + std::string(c.other_tag) + ", " + c.same_tag + "]"
                 : std::string("[dob_ibs, bs]")) +
            "\nscenarios:\n  - {name: a, file: " + base + "}\n  - {name: b, file: " + base +
            ", set: {" + c.key(c.tag) + ": " + c.other_tag + "}}\n" +
            (ctl ? std::string()
                 : "grid: {" + c.key(c.tag) + ": [" + c.other_tag + ", " + c.same_tag +
                       "]}\nper_controller: {bs: {" + c.key(c.tag) + ": " + c.other_tag + "}}\n"));
    const SweepSpec spec = load_sweep(sweep);
    for (const auto& r : expand(spec)) {
      SCOPED_TRACE(r.id);
      const Scenario s = resolve_run(spec, r);
      const std::string tag = dumped(s, c.key(c.tag));
      // Scenario a with no switch on the way keeps the base's keys; anything that went through
      // another alternative starts from the defaults.
      const bool straight = r.scenario == 0 && (ctl || spec.controllers[r.controller_index].type !=
                                                           ControllerParams::Type::kBS);
      if (tag == c.other_tag) {
        expect_switched(s, c);
      } else if (straight) {
        EXPECT_EQ(dumped(s, c.key(c.old_key)), c.old_value);
      } else {
        EXPECT_NE(dumped(s, c.key(c.old_key)), c.old_value);  // dropped on the way: a default
        EXPECT_NE(dumped(s, c.key(c.old_key)), "");
      }
      if (c.common_key) {
        EXPECT_EQ(dumped(s, c.key(c.common_key)), c.common_value);
      }
    }
  }
}

TEST(ConfigChoice, TheRuleOnTrees) {
  // The one function: a tag drops the keys its alternative does not declare and, when it
  // switches alternatives, the old alternative's; common keys, keys of the new alternative set
  // before its tag and keys of no alternative (the loader reports them) stay. An unknown tag
  // (which the loader reports) keeps everything.
  const ChoiceSection& w = *find_choice_section("wind");
  const ConfigNode tree = parse_yaml(
      "{model: ou, mean: [1, 2, 3], sigma: [1, 1, 0], stationary_start: true, turbulence: {}, "
      "gust: {}, typo: 1}",
      "t");
  auto keys_after = [&](const char* tag) {
    ConfigNode t = tree;
    ConfigNode v = parse_yaml(tag, "tag");
    drop_old_alternative(t, w, v);
    std::vector<std::string> k;
    for (const auto& [key, n] : t.map) k.push_back(key);
    return k;
  };
  // stationary_start is a key of both ou and dryden: the old alternative's, so dropped.
  EXPECT_EQ(keys_after("dryden"),
            (std::vector<std::string>{"model", "mean", "turbulence", "typo"}));
  EXPECT_EQ(keys_after("gust"), (std::vector<std::string>{"model", "mean", "gust", "typo"}));
  EXPECT_EQ(keys_after("jmavsim"),
            (std::vector<std::string>{"model", "mean", "sigma", "stationary_start", "typo"}));
  EXPECT_EQ(keys_after("constant"), (std::vector<std::string>{"model", "mean", "typo"}));
  EXPECT_EQ(keys_after("kaimal"),
            (std::vector<std::string>{"model", "mean", "sigma", "stationary_start", "turbulence",
                                      "gust", "typo"}));
  // A section without its tag is its default alternative (ou).
  ConfigNode untagged = parse_yaml("{sigma: [1, 1, 0]}", "t");
  drop_old_alternative(untagged, w, parse_yaml("jmavsim", "tag"));
  EXPECT_TRUE(untagged.find("sigma"));
  drop_old_alternative(untagged, w, parse_yaml("gust", "tag"));
  EXPECT_FALSE(untagged.find("sigma"));
  // merge_into and set_path go through it at any depth of the tree.
  ConfigNode root = parse_yaml("wind: {model: ou, sigma: [1, 1, 0]}\n", "base");
  merge_into(root, parse_yaml("wind: {model: gust, gust: {onset: 3}}\n", "over"));
  EXPECT_FALSE(root.find("wind")->find("sigma"));
  EXPECT_EQ(root.find("wind")->find("gust")->find("onset")->scalar, "3");
  set_path(root, "wind.model", parse_yaml("sinusoid", "v"), "test");
  EXPECT_FALSE(root.find("wind")->find("gust"));
  set_path(root, "wind", parse_yaml("{model: csv, csv: {path: x.csv}}", "v"), "test");
  EXPECT_EQ(root.find("wind")->find("csv")->find("path")->scalar, "x.csv");
}

TEST_F(ConfigTempDir, DumpsShowOnlyTheChosenAlternativeAndRoundTripForEveryOne) {
  const std::string csv = write("w.csv", "t,wn,we,wd\n0,1,2,3\n10,0,0,0\n");
  const std::string path = write("p.csv", "t,x,y,z\n0,0,0,-1\n10,1,0,-1\n");
  for (const ChoiceSection& c : choice_sections()) {
    for (const auto& [tag, alternative] : c.options) {
      SCOPED_TRACE(c.path + "." + c.tag + " " + tag);
      std::vector<std::string> set = {c.path + "." + c.tag + "=" + tag};
      if (c.path == "wind" && tag == "csv") set.push_back("wind.csv.path=" + csv);
      // The references whose defaults are no path: waypoints, a file.
      if (c.path == "trajectory" && tag == "min_snap")
        set.push_back("trajectory.waypoints=[[0, 0, -1], [1, 0, -1]]");
      if (c.path == "trajectory" && tag == "csv") set.push_back("trajectory.path=" + path);
      if (tag == "plugin")  // a plug-in needs its library
        set.push_back("controller.plugin.library=" + std::string(DOBIBS_TEST_PLUGIN_DIR) +
                      "/libplugin_pd.so");
      const Scenario s = default_scenario(set);
      const std::string once = dump_scenario(s);
      const ConfigNode t = parse_yaml(once, "dump");
      std::vector<std::string> keys;
      for (const auto& [k, v] : t.find(c.path)->map) keys.push_back(k);
      std::vector<std::string> expected = c.common;
      for (const auto& k : c.alternative_keys.at(alternative)) expected.push_back(k);
      EXPECT_EQ(keys, expected);
      // dump -> load -> dump is a fixed point, with the same tag.
      const Scenario back = scenario_from_tree(parse_yaml(once, "dump"));
      EXPECT_EQ(dumped(back, c.path + "." + c.tag), tag);
      EXPECT_EQ(dump_scenario(back), once);
    }
  }
}

TEST_F(ConfigTempDir, AnotherAlternativesKeyIsRefusedNamingItsOwners) {
  // wind.sigma with a constant wind (accepted and ignored before the choice was one rule).
  const std::string f =
      write("sigma.yaml", "wind:\n  model: constant\n  mean: [0, -5, 0]\n  sigma: [1, 1, 0]\n");
  expect_contains(config_error([&] { load_scenario(f); }),
                  {"sigma.yaml:4:10: wind.sigma: a key of wind.model ou, jmavsim, not of "
                   "wind.model constant: only the chosen alternative's keys are read; expected "
                   "one of: model, mean, step"});
  // A key two alternatives share names both owners' tags.
  const std::string g = write("start.yaml", "wind: {model: gust, stationary_start: true}\n");
  expect_contains(config_error([&] { load_scenario(g); }),
                  {"start.yaml:1:39: wind.stationary_start: a key of wind.model ou, jmavsim, "
                   "dryden, von_karman, not of wind.model gust",
                   "expected one of: model, mean, step, gust"});
  // The gust's airspeed is its own (wind.gust.airspeed), not the turbulence section's.
  const std::string h = write("air.yaml", "wind: {model: gust, turbulence: {airspeed: 5}}\n");
  expect_contains(config_error([&] { load_scenario(h); }),
                  {"air.yaml:1:33: wind.turbulence: a key of wind.model dryden, von_karman"});
  const std::string d =
      write("force.yaml", "disturbance: {model: linear_drag, force: [1, 0, 0]}\n");
  expect_contains(config_error([&] { load_scenario(d); }),
                  {"force.yaml:1:42: disturbance.force: a key of disturbance.model constant, not "
                   "of disturbance.model linear_drag",
                   "expected one of: model, aero, linear_coefficient"});
  const std::string t = write("traj.yaml", "trajectory: {type: hover, radius: 2}\n");
  expect_contains(config_error([&] { load_scenario(t); }),
                  {"traj.yaml:1:35: trajectory.radius: a key of trajectory.type circle, not of "
                   "trajectory.type hover",
                   "expected one of: type, position"});
  // A key of no alternative stays an unknown key, with the hint.
  const std::string u = write("u.yaml", "wind: {model: ou, sigmaa: [1, 1, 0]}\n");
  expect_contains(config_error([&] { load_scenario(u); }),
                  {"unknown key 'wind.sigmaa' (did you mean 'sigma'?)"});
}

TEST(ConfigChoice, InCodeTheTagAndItsAlternativeMustAgree) {
  WindParams p;
  p.select(WindParams::Model::kJmavsim);
  p.ou().sigma = Vec3(1.0, 2.0, 0.0);
  p.select(WindParams::Model::kOrnsteinUhlenbeck);  // the same alternative: kept
  EXPECT_EQ(p.ou().sigma, Vec3(1.0, 2.0, 0.0));
  p.select(WindParams::Model::kGust);  // another: its defaults
  EXPECT_EQ(p.gust().onset, GustParams{}.onset);
  WindParams wrong;
  wrong.model = WindParams::Model::kDryden;  // params left ou: a programming error
  EXPECT_THROW(WindProcess(wrong, 1), std::logic_error);
  Scenario s;
  s.wind = wrong;
  EXPECT_THROW(dump_scenario(s), std::logic_error);
}

TEST(ConfigFiles, EveryScenarioRunsTheSameFromItsDump) {
  // A dump loads back to a scenario that flies the same, bit for bit (2 s of each config).
  struct Last final : SampleSink {
    std::vector<double> y;
    void on_sample(const TraceSample& x) override {
      y = {x.t, x.p.x(), x.p.y(), x.p.z(), x.v.x(), x.v.y(), x.v.z(), x.wind.x(), x.wind.y()};
    }
  };
  for (const auto& f : scenario_configs()) {
    if (f.parent_path().filename() == "vehicles") continue;
    SCOPED_TRACE(f.string());
    const Scenario s = load_scenario(f.string(), {"duration=2", "metrics.window_start=1"});
    const Scenario back = scenario_from_tree(parse_yaml(dump_scenario(s), "dump"));
    Last a, b;
    const RunResult ra = simulate(s, &a), rb = simulate(back, &b);
    EXPECT_EQ(ra.status, rb.status);
    ASSERT_FALSE(a.y.empty());
    EXPECT_EQ(a.y, b.y);
  }
}
