// Declared channels (core/channels.hpp) and the run-time check of what a law writes against
// what it declares: a law that leaves a channel unwritten, or writes it with another size,
// stops the run with an error naming the law and the channel (never zeros in a trace).
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "dobibs/core/channels.hpp"
#include "dobibs/core/controller.hpp"
#include "dobibs/core/trace.hpp"
#include "dobibs/io/config.hpp"
#include "dobibs/sim/simulator.hpp"

using namespace dobibs;

TEST(ChannelLayout, OffsetsSizesAndColumnsFollowTheDeclaration) {
  ChannelLayout l;
  const auto a = l.add<3>("a", "m", "a vector");
  const auto b = l.add<1>("b", "N", "a scalar");
  const int c = l.add("c", 4, "1", "four values");
  const auto d = l.add<3>("d", "s", "another vector");
  EXPECT_EQ(a.offset, 0);
  EXPECT_EQ(b.offset, 3);
  EXPECT_EQ(l.channels()[static_cast<std::size_t>(c)].offset, 4);
  EXPECT_EQ(d.offset, 8);
  EXPECT_EQ(d.index, 3);
  EXPECT_EQ(l.size(), 11);
  EXPECT_EQ(l.count(), 4);
  EXPECT_EQ(l.columns(), (std::vector<std::string>{"a_x", "a_y", "a_z", "b", "c_0", "c_1", "c_2",
                                                   "c_3", "d_x", "d_y", "d_z"}));
  ASSERT_NE(l.find("c"), nullptr);
  EXPECT_EQ(l.find("c")->size, 4);
  EXPECT_EQ(l.find("e"), nullptr);
}

TEST(ChannelLayout, RefusesEmptyRepeatedAndEmptyNames) {
  ChannelLayout l;
  l.add<1>("u", "N", "thrust");
  EXPECT_THROW(l.add<3>("u", "N", "again"), std::invalid_argument);
  EXPECT_THROW(l.add("", 1, "N", "no name"), std::invalid_argument);
  EXPECT_THROW(l.add("w", 0, "N", "no values"), std::invalid_argument);
  EXPECT_EQ(l.size(), 1);
}

TEST(ChannelValues, CompleteOnlyWhenEveryChannelIsWrittenWithItsSize) {
  ChannelLayout l;
  const auto a = l.add<3>("a", "m", "a vector");
  const auto b = l.add<1>("b", "N", "a scalar");
  const int c = l.add("c", 2, "1", "two values");
  ChannelValues v(l);
  v.begin();
  EXPECT_FALSE(v.complete());
  EXPECT_NE(v.problem().find("'a'"), std::string::npos) << v.problem();
  v.set(a, Vec3(1, 2, 3));
  v.set(b, 4.0);
  EXPECT_FALSE(v.complete());
  EXPECT_NE(v.problem().find("did not write channel 'c' (2 values declared)"), std::string::npos)
      << v.problem();
  const double two[2] = {5, 6};
  EXPECT_TRUE(v.set(c, two));
  EXPECT_TRUE(v.complete()) << v.problem();
  EXPECT_EQ(std::vector<double>(v.values().begin(), v.values().end()),
            (std::vector<double>{1, 2, 3, 4, 5, 6}));
  // Writing a channel twice counts once; begin() forgets what was written.
  v.set(b, 7.0);
  EXPECT_TRUE(v.complete());
  v.begin();
  EXPECT_FALSE(v.complete());
  v.set_all_zero();
  EXPECT_TRUE(v.complete());
  for (double x : v.values()) EXPECT_EQ(x, 0.0);
}

TEST(ChannelValues, ASizeMismatchIsNamedAndWritesNothing) {
  ChannelLayout l;
  l.add<3>("d_hat", "N", "estimate");
  ChannelValues v(l);
  v.begin();
  const double five[5] = {1, 2, 3, 4, 5};
  EXPECT_FALSE(v.set(0, five));
  EXPECT_FALSE(v.complete());
  EXPECT_EQ(v.problem(), "wrote 5 values into channel 'd_hat', declared with 3");
  for (double x : v.values()) EXPECT_EQ(x, 0.0);
  // A set after the mismatch does not hide it until begin().
  const double three[3] = {1, 2, 3};
  EXPECT_TRUE(v.set(0, three));
  EXPECT_FALSE(v.complete());
  EXPECT_FALSE(v.set(7, three));
  v.begin();
  EXPECT_TRUE(v.set(0, three));
  EXPECT_TRUE(v.complete());
}

namespace {

/// A hover law that declares two log channels and, when `skip` is set, writes only the first.
class ForgetfulLaw final : public Controller {
 public:
  explicit ForgetfulLaw(bool skip) : skip_(skip) {
    thrust_ = log_.add<1>("thrust", "N", "the thrust it commands");
    error_ = log_.add<3>("error", "m", "position error");
  }
  std::string name() const override { return "forgetful"; }
  void initial_state(double, const Measurement&, std::span<double>) const override {}
  ControllerStatus evaluate(double, const Measurement& y, const ReferenceSample& ref,
                            std::span<const double>, std::span<double>, ControlCommand& cmd,
                            ChannelValues* log) const override {
    const Vec3 e = y.p - ref.d[0];
    cmd = ControlCommand{};
    // A PD law on the position error: stays near the reference for a few seconds.
    const Vec3 F = 1.6 * (-4.0 * e - 3.0 * y.v) - 1.6 * 9.81 * kN3;
    cmd.thrust = -F.dot(y.R.col(2));
    if (log) {
      log->set(thrust_, cmd.thrust);
      if (!skip_) log->set(error_, e);
    }
    return ControllerStatus::kOk;
  }

 private:
  bool skip_;
  ChannelId<1> thrust_;
  ChannelId<3> error_;
};

Scenario short_hover() {
  return default_scenario({"duration=0.5", "trajectory={type: hover, position: [0.5, 0.5, -1]}",
                           "wind.model=none", "metrics.window_start=0"});
}

}  // namespace

TEST(LogContract, ALawThatSkipsADeclaredChannelStopsTheRunNamingIt) {
  const Scenario sc = short_hover();
  for (const char* mode : {"sampled", "continuous"}) {
    const Scenario s = with_overrides(sc, {std::string("controller.mode=") + mode});
    TraceRecorder rec;
    try {
      simulate(s, &rec, nullptr, [](const ControllerParams&, const VehicleParams&) {
        return std::make_unique<ForgetfulLaw>(true);
      });
      ADD_FAILURE() << mode << ": the run went on with a channel never written";
    } catch (const std::logic_error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("controller 'forgetful'"), std::string::npos) << m;
      EXPECT_NE(m.find("did not write channel 'error' (3 values declared)"), std::string::npos)
          << m;
    }
  }
}

TEST(LogContract, TheSameLawWritingEveryChannelFliesAndItsLogIsRecorded) {
  TraceRecorder rec;
  const RunResult r =
      simulate(short_hover(), &rec, nullptr, [](const ControllerParams&, const VehicleParams&) {
        return std::make_unique<ForgetfulLaw>(false);
      });
  EXPECT_TRUE(r.ok()) << r.reason;
  ASSERT_EQ(r.controller_channels.size(), 2u);
  EXPECT_EQ(r.controller_channels[1].name, "error");
  ASSERT_FALSE(rec.samples.empty());
  for (const auto& s : rec.samples) ASSERT_EQ(s.log.size(), 4u);
  // The logged thrust is what the law commanded at its last tick, the error what it saw.
  EXPECT_EQ(rec.samples.back().log[0], rec.samples.back().command.thrust);
}

TEST(LogContract, WithoutASinkNoLogIsBuiltSoTheSkippedChannelGoesUnnoticed) {
  // Cost only what is used: a run that records no trace never asks the law for its log.
  const RunResult r =
      simulate(short_hover(), nullptr, nullptr, [](const ControllerParams&, const VehicleParams&) {
        return std::make_unique<ForgetfulLaw>(true);
      });
  EXPECT_TRUE(r.ok()) << r.reason;
}
