// Vehicles and references from configs: the geometry keys (vehicle.layout, rotor, rotors,
// motor, aero, a 3 x 3 inertia) and the trajectory types min_snap, csv, lissajous and step load,
// resolve and fly; the paper's vehicle written as `layout: quad_x` flies bit for bit as without
// it; the presets hover; bad input names the file, the key and what was expected.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "dobibs/core/plant.hpp"
#include "dobibs/core/references.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/sim/simulator.hpp"

using namespace dobibs;
namespace fs = std::filesystem;

namespace {

const fs::path kRepo = DOBIBS_SOURCE_DIR;
const fs::path kPaper = kRepo / "configs" / "paper" / "scenario.yaml";

/// Every sample's state and rotor thrusts.
struct Keep final : SampleSink {
  std::vector<TraceSample> s;
  void on_sample(const TraceSample& x) override { s.push_back(x); }
  bool wants_controller_log() const override { return false; }
};

std::string config_error(const std::vector<std::string>& overrides, const fs::path& file = kPaper) {
  try {
    load_scenario(file.string(), overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected ConfigError";
  return {};
}

void expect_contains(const std::string& m, std::initializer_list<std::string> parts) {
  for (const auto& p : parts) EXPECT_NE(m.find(p), std::string::npos) << "'" << p << "' in: " << m;
}

/// A file in a fresh temporary directory.
struct TempFile {
  fs::path path;
  TempFile(const std::string& name, const std::string& text) {
    std::random_device rd;
    path = fs::temp_directory_path() / ("dobibs-vehicles-" + std::to_string(rd())) / name;
    fs::create_directories(path.parent_path());
    std::ofstream(path) << text;
  }
  ~TempFile() {
    std::error_code ec;
    fs::remove_all(path.parent_path(), ec);
  }
};

}  // namespace

TEST(ConfigVehicle, PaperQuadWrittenAsALayoutFliesBitForBit) {
  const std::vector<std::string> shortened = {"duration=3", "metrics.window_start=1"};
  std::vector<std::string> layout = shortened;
  layout.push_back("vehicle.layout=quad_x");
  const Scenario a = load_scenario(kPaper.string(), shortened);
  const Scenario b = load_scenario(kPaper.string(), layout);
  ASSERT_FALSE(a.vehicle.geometry);
  ASSERT_TRUE(b.vehicle.geometry);
  Keep ka, kb;
  ASSERT_TRUE(simulate(a, &ka).ok());
  ASSERT_TRUE(simulate(b, &kb).ok());
  ASSERT_EQ(ka.s.size(), kb.s.size());
  for (std::size_t i = 0; i < ka.s.size(); ++i) {
    ASSERT_EQ(ka.s[i].p, kb.s[i].p) << "sample " << i;
    ASSERT_EQ(ka.s[i].q, kb.s[i].q) << "sample " << i;
    ASSERT_EQ(ka.s[i].plant.rotor_thrust, kb.s[i].plant.rotor_thrust) << "sample " << i;
  }
}

TEST(ConfigVehicle, RotorListResolvesLikeTheLayout) {
  const Scenario hexa =
      load_scenario(kPaper.string(), {"vehicle.layout=hexa_x", "vehicle.arm_length=0.25"});
  const VehicleModel v = resolve_vehicle(hexa);
  ASSERT_EQ(v.rotor_count(), 6);
  std::string rotors = "vehicle.rotors=[";
  for (int i = 0; i < 6; ++i) {
    const Vec3 r = v.rotors[static_cast<std::size_t>(i)].position;
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s{position: [%.17g, %.17g, %.17g], spin: %s}", i ? ", " : "",
                  r.x(), r.y(), r.z(),
                  v.rotors[static_cast<std::size_t>(i)].spin > 0 ? "ccw" : "cw");
    rotors += buf;
  }
  rotors += "]";
  const VehicleModel w = resolve_vehicle(load_scenario(kPaper.string(), {rotors}));
  ASSERT_EQ(w.rotor_count(), 6);
  for (int i = 0; i < 6; ++i) {
    const auto& p = v.rotors[static_cast<std::size_t>(i)];
    const auto& q = w.rotors[static_cast<std::size_t>(i)];
    EXPECT_EQ(p.position, q.position);
    EXPECT_EQ(p.spin, q.spin);
    EXPECT_EQ(p.axis, q.axis);
    EXPECT_EQ(p.max_thrust, q.max_thrust);
    EXPECT_EQ(p.torque_ratio, q.torque_ratio);
    EXPECT_EQ(p.time_constant, q.time_constant);
  }
}

TEST(ConfigVehicle, RotorSpeedLimitsAndTorqueCoefficientResolve) {
  const Scenario s = load_scenario(
      kPaper.string(), {"vehicle.layout=quad_x", "vehicle.rotor.thrust_coefficient=5.57e-6",
                        "vehicle.rotor.torque_coefficient=1.36e-7", "vehicle.rotor.max_speed=1500",
                        "vehicle.rotor.min_speed=100", "vehicle.motor.model=rotor_speed"});
  const VehicleModel v = resolve_vehicle(s);
  for (const RotorParams& r : v.rotors) {
    EXPECT_DOUBLE_EQ(r.max_thrust, 5.57e-6 * 1500.0 * 1500.0);
    EXPECT_DOUBLE_EQ(r.min_thrust, 5.57e-6 * 100.0 * 100.0);
    EXPECT_DOUBLE_EQ(r.torque_ratio, 1.36e-7 / 5.57e-6);
  }
  EXPECT_EQ(v.motor, MotorModel::kRotorSpeed);
}

TEST(ConfigVehicle, FullInertiaTensorIsRead) {
  const Scenario s = load_scenario(
      kPaper.string(), {"vehicle.inertia=[[0.03, 0, 0.001], [0, 0.031, 0], [0.001, 0, 0.05]]"});
  ASSERT_TRUE(s.vehicle.geometry);
  ASSERT_TRUE(s.vehicle.inertia_tensor);
  EXPECT_EQ((*s.vehicle.inertia_tensor)(0, 2), 0.001);
  EXPECT_EQ(s.vehicle.inertia, Vec3(0.03, 0.031, 0.05));  // the laws' diagonal model
  EXPECT_EQ(make_plant(s).model().inertia(2, 0), 0.001);
  // Dumped and read back unchanged.
  const Scenario back = scenario_from_tree(parse_yaml(dump_scenario(s), "dump"));
  EXPECT_EQ(*back.vehicle.inertia_tensor, *s.vehicle.inertia_tensor);
}

TEST(ConfigVehicle, BadVehiclesAreConfigErrorsNamingTheField) {
  // Four rotors spinning the same way: no yaw torque without thrust.
  expect_contains(config_error({"vehicle.rotors=[{position: [0.1, 0.1, 0], spin: ccw}, "
                                "{position: [-0.1, -0.1, 0], spin: ccw}, "
                                "{position: [0.1, -0.1, 0], spin: ccw}, "
                                "{position: [-0.1, 0.1, 0], spin: ccw}]"}),
                  {"anclq2.yaml:", "vehicle.rotors", "yaw"});
  expect_contains(config_error({"vehicle.rotors=[{position: [0.1, 0.1, 0]}]"}),
                  {"vehicle.rotors[0].spin", "ccw or cw"});
  expect_contains(config_error({"vehicle.rotors=[{position: [0.1, 0.1, 0], spin: up}]"}),
                  {"vehicle.rotors[0].spin"});
  expect_contains(
      config_error({"vehicle.layout=hexa_x", "vehicle.rotor.max_thrust=5",
                    "vehicle.rotor.max_speed=900", "vehicle.rotor.thrust_coefficient=1e-5"}),
      {"vehicle.rotor", "max_thrust or max_speed"});
  expect_contains(config_error({"vehicle.layout=hexa_x", "vehicle.rotor.max_speed=900"}),
                  {"vehicle.rotor.max_speed", "thrust_coefficient"});
  expect_contains(config_error({"vehicle.layout=octagon"}),
                  {"vehicle.layout", "quad_x", "hexa_x", "octo_x"});
  expect_contains(config_error({"vehicle.rotors=[{position: [0.1, 0.1, 0], spin: cw, axes: 1}]"}),
                  {"vehicle.rotors[0]", "axes", "axis"});
  expect_contains(config_error({"vehicle.inertia=[[0.03, 0.01, 0], [0, 0.03, 0], [0, 0, 0.05]]"}),
                  {"vehicle.inertia", "symmetric"});
  expect_contains(config_error({"vehicle.inertia=[[0.03, 0, 0], [0, 0.03], [0, 0, 0.05]]"}),
                  {"vehicle.inertia[1]", "a row of 3 numbers"});
  // A hexa too heavy for its rotors.
  expect_contains(config_error({"vehicle.layout=hexa_x", "vehicle.mass=6"}), {"vehicle", "lift"});
}

TEST(ConfigVehicle, SitlReplicaRefusesOtherVehicles) {
  expect_contains(config_error({"vehicle.layout=hexa_x"}, kRepo / "configs" / "sitl" / "2019.yaml"),
                  {"sitl.enabled", "paper's quadrotor"});
}

TEST(ConfigVehicle, HexaWaypointExampleFlies) {
  Scenario s = load_scenario((kRepo / "configs" / "examples" / "hexa-waypoints.yaml").string());
  ASSERT_EQ(resolve_vehicle(s).rotor_count(), 6);
  ASSERT_TRUE(std::holds_alternative<MinSnapParams>(s.trajectory));
  Keep k;
  const RunResult r = simulate(s, &k);
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_EQ(k.s.back().plant.rotor_thrust.size(), 6);
  // Within 10 cm RMS of the path in the example's wind (measured: see docs/vehicles.md).
  EXPECT_LT(r.metrics.rmse, 0.10);
  EXPECT_GT(r.metrics.rmse, 0.0);
}

TEST(ConfigVehicle, CsvReferenceExampleFlies) {
  Scenario s = load_scenario((kRepo / "configs" / "examples" / "csv-reference.yaml").string());
  ASSERT_TRUE(std::holds_alternative<CsvReferenceParams>(s.trajectory));
  Keep k;
  const RunResult r = simulate(s, &k);
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_LT(r.metrics.rmse, 0.10);
}

// The Crazyflie preset does not hover under these laws with the paper's gains and sensors
// (docs/vehicles.md, "Flying the presets").
TEST(ConfigVehicle, PresetsHoverWithEveryBacksteppingLaw) {
  for (const char* preset : {"hummingbird", "iris"}) {
    for (const char* law : {"bs", "dob_bs", "ibs", "dob_ibs"}) {
      SCOPED_TRACE(std::string(preset) + " " + law);
      const std::string v =
          (kRepo / "configs" / "vehicles" / (std::string(preset) + ".yaml")).string();
      TempFile f("s.yaml", "base: " + kPaper.string() + "\nvehicle: " + v +
                               "\nduration: 10\ntrajectory: {type: hover, position: [0, 0, -1]}\n"
                               "wind: {model: none}\nmetrics: {window_start: 5}\n"
                               "controller: {type: " +
                               law + "}\n");
      const Scenario s = load_scenario(f.path.string());
      const RunResult r = simulate(s);
      ASSERT_TRUE(r.ok()) << r.reason;
      EXPECT_LT(r.metrics.max_error, 0.05);
    }
  }
}

TEST(ConfigReference, TypesLoadAndMatchTheirClasses) {
  const Scenario l = load_scenario(
      kPaper.string(), {"trajectory={type: lissajous, amplitude: [1, 0.5, 0], frequency: [0.1, "
                        "0.2, 0], center: [0, 0, -1]}"});
  const auto* lp = std::get_if<LissajousParams>(&l.trajectory);
  ASSERT_TRUE(lp);
  EXPECT_EQ(lp->frequency, Vec3(0.1, 0.2, 0.0));
  const Scenario st =
      load_scenario(kPaper.string(), {"trajectory={type: step, from: [0, 0, -1], to: [1, 0, -1], "
                                      "time: 2, yaw_from: 0, yaw_to: 1}"});
  const auto ref = make_trajectory(st.trajectory);
  EXPECT_EQ(ref->evaluate(2.5).d[0], Vec3(1, 0, -1));
  EXPECT_EQ(ref->evaluate(2.5).yaw[0], 1.0);
  const Scenario ms = load_scenario(
      kPaper.string(), {"trajectory={type: min_snap, waypoints: [[0, 0, -1], [1, 0, -1], [1, 1, "
                        "-1]], times: [0, 2, 5], yaw: [0, 0.5, 1]}"});
  const auto m = make_trajectory(ms.trajectory);
  EXPECT_NEAR((m->evaluate(2.0).d[0] - Vec3(1, 0, -1)).norm(), 0.0, 1e-11);
  EXPECT_NEAR(m->evaluate(5.0).yaw[0], 1.0, 1e-11);
  // Dumps load back to the same reference.
  for (const Scenario* s : {&l, &st, &ms}) {
    const Scenario back = scenario_from_tree(parse_yaml(dump_scenario(*s), "dump"));
    EXPECT_EQ(dump_scenario(back), dump_scenario(*s));
  }
}

TEST(ConfigReference, BadReferencesAreConfigErrors) {
  expect_contains(config_error({"trajectory={type: min_snap, waypoints: [[0, 0, -1]]}"}),
                  {"trajectory", "waypoints"});
  expect_contains(config_error({"trajectory={type: min_snap, waypoints: [[0, 0, -1], [1, 0]]}"}),
                  {"trajectory.waypoints[1]", "[x, y, z]"});
  expect_contains(config_error({"trajectory={type: min_snap, waypoints: [[0, 0, -1], [1, 0, -1]], "
                                "times: [0, 2, 3]}"}),
                  {"trajectory", "times"});
  expect_contains(config_error({"trajectory={type: csv}"}), {"trajectory.path", "CSV"});
  expect_contains(config_error({"trajectory={type: csv, path: /nonexistent/p.csv}"}),
                  {"/nonexistent/p.csv"});
  expect_contains(config_error({"trajectory={type: step, yaw_from: 1}"}),
                  {"trajectory.yaw_from", "yaw_to"});
  expect_contains(config_error({"trajectory={type: spline}"}), {"trajectory.type", "min_snap"});
}
