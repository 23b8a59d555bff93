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
#include "dobibs/io/atomic_file.hpp"
#include "dobibs/io/config.hpp"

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
  EXPECT_EQ(s.wind.sigma, Vec3(6, 8, 0));  // the paper's, merged under the file's keys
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
  ASSERT_NE(find_variant_section("trajectory"), nullptr);
  EXPECT_STREQ(find_variant_section("trajectory")->default_type, "figure8");
  EXPECT_EQ(find_variant_section("vehicle"), nullptr);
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
    const Scenario s = default_scenario({std::string("controller.type=") + e.name});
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
// hand for a 100 s run, and the check that names the dominant key.
TEST(WorkLimit, EstimateCountsEachKindOfEvent) {
  Scenario s = default_scenario();
  s.duration = 100.0;
  s.wind.model = WindParams::Model::kOrnsteinUhlenbeck;
  s.wind.step = 0.01;              // 10 000 wind steps x 1
  s.sensors.position.rate = 50.0;  // 5 000 samples x 1
  s.sensors.velocity.rate = 0.0;
  s.sensors.velocity.noise_std.setZero();
  s.sensors.velocity.delay = 0.0;
  s.sensors.attitude = s.sensors.velocity;
  s.sensors.body_rate = s.sensors.velocity;
  s.controller.mode = ControllerParams::Mode::kSampled;
  s.controller.rate = 250.0;    // 25 000 ticks x 10
  s.output.rate = 100.0;        // 10 000 samples x 100
  s.integrator.max_step = 0.0;  // no forced solver steps
  double total = 0.0;
  for (const auto& t : work_estimate(s)) total += t.work();
  EXPECT_DOUBLE_EQ(total, 10000.0 + 5000.0 + 250000.0 + 1000000.0);
  s.integrator.max_step = 0.001;                            // + 100 000 steps x 10
  s.controller.mode = ControllerParams::Mode::kContinuous;  // - the ticks
  s.sensors.position.delay = 0.04;                          // + 5 000 visibility instants
  total = 0.0;
  for (const auto& t : work_estimate(s)) total += t.work();
  EXPECT_DOUBLE_EQ(total, 10000.0 + 10000.0 + 1000000.0 + 1000000.0);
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
