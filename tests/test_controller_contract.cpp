// The contract every registered controller must meet (Crocoddyl-style: one suite over the
// factory of genuinely different laws). A new law gets these for free by its registry line.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <set>

#include "dobibs/core/controller_registry.hpp"
#include "dobibs/core/random.hpp"
#include "dobibs/io/config.hpp"

using namespace dobibs;

namespace dobibs {
// gtest prints a parameter by its name instead of its bytes.
void PrintTo(const ControllerEntry& e, std::ostream* os) { *os << e.name; }
}  // namespace dobibs

namespace {

class ControllerContract : public ::testing::TestWithParam<ControllerEntry> {
 protected:
  std::unique_ptr<Controller> make() const {
    ControllerParams p;
    p.select(GetParam().type);
    // The plug-in entry flies the example PD law built in the tree (tests/CMakeLists.txt).
    if (GetParam().type == ControllerParams::Type::kPlugin)
      p = default_scenario({"controller.type=plugin",
                            "controller.plugin.library=" + std::string(DOBIBS_TEST_PLUGIN_DIR) +
                                "/libplugin_pd.so"})
              .controller;
    return make_controller(p, VehicleParams{});
  }
  static Measurement hover() {
    return {Vec3(0, 0, -1), Vec3::Zero(), Mat3::Identity(), Vec3::Zero()};
  }
};

}  // namespace

TEST_P(ControllerContract, DeclaredStateChannelsAndGuardsAreConsistent) {
  const auto c = make();
  EXPECT_EQ(static_cast<int>(c->state_names().size()), c->state_size());
  const auto ch = c->log_channels();
  std::set<std::string> names;
  for (const auto& k : ch) {
    EXPECT_GE(k.size, 1) << k.name;
    EXPECT_FALSE(k.unit.empty()) << k.name;
    EXPECT_FALSE(k.description.empty()) << k.name;
    EXPECT_TRUE(names.insert(k.name).second) << "duplicate channel " << k.name;
  }
  EXPECT_EQ(static_cast<int>(channel_columns(ch).size()), channel_values(ch));
  EXPECT_EQ(channel_values(ch), c->log_layout().size());
  // Offsets are consecutive in declaration order, for the state and the log.
  for (const ChannelLayout* l : {&c->state_layout(), &c->log_layout()}) {
    int offset = 0;
    for (const auto& k : l->channels()) {
      EXPECT_EQ(k.offset, offset) << k.name;
      offset += k.size;
    }
    EXPECT_EQ(offset, l->size());
  }
  // An evaluation with a log writes every declared channel, with its declared size.
  std::vector<double> x(c->state_size()), xu(c->state_size());
  c->initial_state(0.0, hover(), x);
  ControlCommand cmd;
  ChannelValues log(c->log_layout());
  log.begin();
  ASSERT_EQ(c->evaluate(0.0, hover(), Hover(HoverParams{}).evaluate(0.0), x, xu, cmd, &log),
            ControllerStatus::kOk);
  EXPECT_TRUE(log.complete()) << log.problem();
  // Guards hold at switch-on.
  std::vector<double> g(c->guards().size(), -1.0);
  c->guard_values(x, g);
  for (double gi : g) EXPECT_GT(gi, 0.0);
  // A plug-in's law carries the name it declares (the example's "PD").
  EXPECT_EQ(c->name(),
            GetParam().type == ControllerParams::Type::kPlugin ? "PD" : GetParam().display);
}

TEST_P(ControllerContract, HoverAtTheReferenceGivesHoverThrustAndZeroTorque) {
  const auto c = make();
  const VehicleParams v;
  const Measurement m = hover();
  const ReferenceSample ref = Hover(HoverParams{}).evaluate(0.0);
  std::vector<double> x(c->state_size()), xu(c->state_size());
  c->initial_state(0.0, m, x);
  ControlCommand cmd;
  ASSERT_EQ(c->evaluate(0.0, m, ref, x, xu, cmd, nullptr), ControllerStatus::kOk);
  EXPECT_NEAR(cmd.thrust, v.mass * v.gravity, 1e-9);
  EXPECT_LT(cmd.torque.norm(), 1e-12);
  // At equilibrium the state does not move: x' = 0, or x(t + h) = x for a discrete law.
  for (size_t i = 0; i < x.size(); ++i) {
    const double expect = c->state_update() == StateUpdate::kDerivative ? 0.0 : x[i];
    EXPECT_NEAR(xu[i], expect, 1e-9) << c->state_names()[i];
  }
}

TEST_P(ControllerContract, FiniteInputsGiveFiniteOutputsBitForBitRepeatable) {
  const auto c = make();
  const Figure8 traj{Figure8Params{}};
  RandomStream rng(42);
  for (int trial = 0; trial < 200; ++trial) {
    Measurement m;
    for (int i = 0; i < 3; ++i) {
      m.p[i] = 2 * rng.normal();
      m.v[i] = 3 * rng.normal();
      m.omega[i] = rng.normal();
    }
    m.R = Quat(rng.normal(), 0.3 * rng.normal(), 0.3 * rng.normal(), rng.normal())
              .normalized()
              .toRotationMatrix();
    std::vector<double> x(c->state_size());
    c->initial_state(0.0, m, x);
    for (auto& xi : x) xi += 0.1 * rng.normal();
    const double t = 30.0 * rng.uniform();
    std::vector<double> x1(x.size()), x2(x.size());
    ControlCommand c1, c2, c3;
    ChannelValues l1(c->log_layout()), l2(c->log_layout());
    l1.begin();
    l2.begin();
    std::vector<double> x3(x.size());
    ASSERT_EQ(c->evaluate(t, m, traj.evaluate(t), x, x1, c1, &l1), ControllerStatus::kOk);
    ASSERT_EQ(c->evaluate(t, m, traj.evaluate(t), x, x2, c2, &l2), ControllerStatus::kOk);
    // Without a log: the same command and state update (the log costs nothing it changes).
    ASSERT_EQ(c->evaluate(t, m, traj.evaluate(t), x, x3, c3, nullptr), ControllerStatus::kOk);
    EXPECT_TRUE(l1.complete()) << l1.problem();
    EXPECT_TRUE(std::isfinite(c1.thrust) && c1.torque.allFinite());
    for (double d : x1) EXPECT_TRUE(std::isfinite(d));
    for (double d : l1.values()) EXPECT_TRUE(std::isfinite(d));
    EXPECT_TRUE(x1.empty() || std::memcmp(x1.data(), x2.data(), x1.size() * sizeof(double)) == 0);
    EXPECT_TRUE(x1.empty() || std::memcmp(x1.data(), x3.data(), x1.size() * sizeof(double)) == 0);
    EXPECT_TRUE(l1.values().empty() || std::memcmp(l1.values().data(), l2.values().data(),
                                                   l1.values().size() * sizeof(double)) == 0);
    EXPECT_EQ(std::memcmp(&c1.thrust, &c2.thrust, sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(&c1.thrust, &c3.thrust, sizeof(double)), 0);
    EXPECT_EQ(c1.torque, c2.torque);
    EXPECT_EQ(c1.torque, c3.torque);
    EXPECT_EQ(c1.angular_acceleration.has_value(), c3.angular_acceleration.has_value());
    EXPECT_EQ(c1.rotors.count, c3.rotors.count);
  }
}

TEST_P(ControllerContract, NonFiniteMeasurementIsReported) {
  const auto c = make();
  for (int field = 0; field < 4; ++field) {
    Measurement m = hover();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    if (field == 0) m.p.x() = nan;
    if (field == 1) m.v.y() = nan;
    if (field == 2) m.R(1, 2) = nan;
    if (field == 3) m.omega.z() = nan;
    std::vector<double> x(c->state_size()), xu(c->state_size());
    c->initial_state(0.0, hover(), x);
    ControlCommand cmd;
    EXPECT_EQ(c->evaluate(0.0, m, Hover(HoverParams{}).evaluate(0.0), x, xu, cmd, nullptr),
              ControllerStatus::kNonFiniteInput)
        << "field " << field;
    EXPECT_TRUE(std::isfinite(cmd.thrust) && cmd.torque.allFinite());
    // With a log: every channel written, every value finite (eval-controller printed
    // uninitialised stack values for DOB-IBS here), also in a log that held other values.
    ChannelValues log(c->log_layout());
    std::vector<double> junk(static_cast<std::size_t>(c->log_layout().size()), 12345.0);
    for (int i = 0; i < c->log_layout().count(); ++i) {
      const auto& ch = c->log_channels()[static_cast<std::size_t>(i)];
      log.set(i, std::span<const double>(junk).subspan(static_cast<std::size_t>(ch.offset),
                                                       static_cast<std::size_t>(ch.size)));
    }
    log.begin();
    EXPECT_EQ(c->evaluate(0.0, m, Hover(HoverParams{}).evaluate(0.0), x, xu, cmd, &log),
              ControllerStatus::kNonFiniteInput);
    EXPECT_TRUE(log.complete()) << log.problem() << " (field " << field << ")";
    for (double v : log.values())
      EXPECT_TRUE(std::isfinite(v) && v != 12345.0) << "field " << field;
  }
}

INSTANTIATE_TEST_SUITE_P(Registered, ControllerContract,
                         ::testing::ValuesIn(controller_registry().begin(),
                                             controller_registry().end()),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(ControllerRegistry, NamesAreUniqueAndEveryTypeIsRegistered) {
  std::set<std::string> names, displays;
  for (const auto& e : controller_registry()) {
    EXPECT_TRUE(names.insert(e.name).second) << e.name;
    EXPECT_TRUE(displays.insert(e.display).second) << e.display;
    EXPECT_EQ(find_controller(e.name), &e);
    EXPECT_EQ(&controller_entry(e.type), &e);
    EXPECT_STREQ(to_string(e.type), e.name);
  }
  EXPECT_EQ(find_controller("pid"), nullptr);
  // The paper's four spellings stay valid.
  for (const char* n : {"bs", "dob_bs", "ibs", "dob_ibs"})
    EXPECT_NE(find_controller(n), nullptr) << n;
}
