// The skeleton law of docs/adding-a-controller.md (docs/examples/skeleton_controller.hpp),
// flown through the factory exactly as a registered law would be: the contract the built-in laws
// pass (hover equilibrium, determinism, non-finite input, complete logs) and closed-loop flights
// of the paper's figure-8 in both control-loop modes.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "../docs/examples/skeleton_controller.hpp"
#include "dobibs/core/trace.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/sim/simulator.hpp"

using namespace dobibs;

namespace {

const RigidBodyModel kModel{1.6, Vec3(0.03, 0.03, 0.05), 9.81};

ControllerFactory skeleton(const SkeletonParams& p = {}) {
  return [p](const ControllerParams& cp, const VehicleParams& plant) {
    return std::make_unique<SkeletonController>(p, resolve_model(cp, plant));
  };
}

Measurement at_rest(const Vec3& p) { return {p, Vec3::Zero(), Mat3::Identity(), Vec3::Zero()}; }

ReferenceSample hold(const Vec3& p) {
  ReferenceSample r;
  r.d.fill(Vec3::Zero());
  r.d[0] = p;
  return r;
}

}  // namespace

TEST(SkeletonLaw, DeclaresItsStateAndLogOnce) {
  const SkeletonController law({}, kModel);
  EXPECT_EQ(law.state_size(), 3);
  EXPECT_EQ(law.state_names(), (std::vector<std::string>{"xi_x", "xi_y", "xi_z"}));
  ASSERT_EQ(law.log_channels().size(), 3u);
  EXPECT_EQ(law.log_layout().size(), 7);
}

// At the reference, at rest, level, with xi = 0: hover thrust m g, zero torque, xi' = 0, and the
// log holds what was commanded.
TEST(SkeletonLaw, HoverAtTheReferenceIsAnEquilibrium) {
  const SkeletonController law({}, kModel);
  const Vec3 p(0.5, 0.5, -1.0);
  std::vector<double> x(3, 0.0), xdot(3, 1.0);
  ControlCommand cmd;
  ChannelValues log(law.log_layout());
  log.begin();
  ASSERT_EQ(law.evaluate(0.0, at_rest(p), hold(p), x, xdot, cmd, &log), ControllerStatus::kOk);
  EXPECT_TRUE(log.complete()) << log.problem();
  EXPECT_NEAR(cmd.thrust, 1.6 * 9.81, 1e-12);
  EXPECT_LT(cmd.torque.norm(), 1e-12);
  for (double v : xdot) EXPECT_EQ(v, 0.0);
  EXPECT_EQ(log.values()[6], cmd.thrust);
  // 1 cm below the reference (z down): more thrust, xi grows along the error.
  ASSERT_EQ(law.evaluate(0.0, at_rest(p + Vec3(0, 0, 0.01)), hold(p), x, xdot, cmd, nullptr),
            ControllerStatus::kOk);
  EXPECT_NEAR(cmd.thrust, 1.6 * (9.81 + 4.0 * 0.01), 1e-12);
  EXPECT_NEAR(xdot[2], 0.01, 1e-15);  // (-0.99 + 0.01) - (-1): rounding of the sum
}

TEST(SkeletonLaw, ANonFiniteInputIsReportedWithFiniteOutputs) {
  const SkeletonController law({}, kModel);
  Measurement y = at_rest(Vec3::Zero());
  y.v.x() = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> x(3, 0.0), xdot(3, 0.0);
  ControlCommand cmd;
  ChannelValues log(law.log_layout());
  log.begin();
  EXPECT_EQ(law.evaluate(0.0, y, hold(Vec3::Zero()), x, xdot, cmd, &log),
            ControllerStatus::kNonFiniteInput);
  EXPECT_TRUE(std::isfinite(cmd.thrust) && cmd.torque.allFinite());
  EXPECT_TRUE(log.complete());
}

// The paper's figure-8 with its wind, in both modes: the law flies, the same seed gives the same
// flight bit for bit, and its log reaches the trace. (Tolerance: a PD with these gains tracks
// the 60-s figure-8 to a few centimetres; 0.2 m fails a law that does not track.)
TEST(SkeletonLaw, FliesThePaperScenarioInBothModesDeterministically) {
  for (const char* mode : {"sampled", "continuous"}) {
    const Scenario sc = default_scenario({std::string("controller.mode=") + mode});
    TraceRecorder a, b;
    const RunResult ra = simulate(sc, &a, nullptr, skeleton());
    const RunResult rb = simulate(sc, &b, nullptr, skeleton());
    ASSERT_TRUE(ra.ok()) << mode << ": " << ra.reason;
    EXPECT_LT(ra.metrics.rmse, 0.2) << mode;
    EXPECT_EQ(ra.metrics.rmse, rb.metrics.rmse) << mode;
    ASSERT_EQ(a.samples.size(), b.samples.size());
    for (std::size_t i = 0; i < a.samples.size(); ++i)
      ASSERT_EQ(a.samples[i].log, b.samples[i].log);
    ASSERT_EQ(ra.controller_channels.size(), 3u);
    EXPECT_EQ(ra.controller_channels[2].name, "f");
    EXPECT_EQ(a.samples.back().log.size(), 7u);
  }
}
