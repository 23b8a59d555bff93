// The authors' output path and PX4's multirotor mixer ("4w") on the plant's rotors.
// Expected outputs below were computed by hand from the algorithm of docs/implementation-facts.md,
// "The mixer" (and the five boost cases of PX4 v1.5.5 mixer_multirotor.cpp) with the "4w" scales
//   roll  (-0.927184, 0.777146, 0.927184, -0.777146), pitch (0.374607, -0.629320, 0.374607,
//   -0.629320), yaw (+1, +1, -1, -1)
// and are independent of the implementation.
#include <gtest/gtest.h>

#include "dobibs/core/plant.hpp"
#include "dobibs/sitl/output_path.hpp"

using namespace dobibs;
using namespace dobibs::sitl;

namespace {

void expect_outputs(const MixerInput& in, const Vec4& expected, double boost, double scale) {
  const Px4MultirotorMixer mixer;
  MixerStatus st;
  const Vec4 c = mixer.mix(in, &st);
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(c[i], expected[i], 1e-6) << "rotor " << i << " for roll " << in.roll << " pitch "
                                         << in.pitch << " yaw " << in.yaw << " T " << in.thrust;
  EXPECT_NEAR(st.boost, boost, 1e-6);
  EXPECT_NEAR(st.roll_pitch_scale, scale, 1e-6);
}

}  // namespace

TEST(SitlMixer, QuadWideScalesFromTheAngles) {
  const auto g = quad_wide_geometry();
  const double roll[4] = {-0.927184, 0.777146, 0.927184, -0.777146};
  const double pitch[4] = {0.374607, -0.629320, 0.374607, -0.629320};
  const double yaw[4] = {1, 1, -1, -1};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(g[i].roll_scale, roll[i], 1e-6);
    EXPECT_NEAR(g[i].pitch_scale, pitch[i], 1e-6);
    EXPECT_EQ(g[i].yaw_scale, yaw[i]);
  }
}

TEST(SitlMixer, UnsaturatedInputsAreTheIdealAllocation) {
  // c_i = T + roll r_i + pitch p_i + yaw y_i when everything stays inside [0, 1].
  const Px4MultirotorMixer mixer;
  const auto g = quad_wide_geometry();
  const MixerInput cases[] = {{0.1, 0.05, 0.02, 0.5}, {-0.2, 0.1, -0.1, 0.45}, {0, 0, 0, 0.3}};
  for (const auto& in : cases) {
    MixerStatus st;
    const Vec4 c = mixer.mix(in, &st);
    for (int i = 0; i < 4; ++i) {
      const double ideal = in.thrust + in.roll * g[i].roll_scale + in.pitch * g[i].pitch_scale +
                           in.yaw * g[i].yaw_scale;
      EXPECT_NEAR(c[i], ideal, 1e-15);
    }
    EXPECT_FALSE(st.lower_limit || st.upper_limit || st.yaw_limit);
  }
  // The first case by hand: 0.5 - 0.0927184 + 0.0187303 + 0.02.
  expect_outputs({0.1, 0.05, 0.02, 0.5}, {0.446011944, 0.566248577, 0.591448715, 0.370819384}, 0.0,
                 1.0);
}

TEST(SitlMixer, LowSideBoostFits) {
  // T = 0.1, roll 0.15: min = 0.1 - 0.1390776 < 0, boost 0.0390776 <= 0.5 T: shift up.
  expect_outputs({0.15, 0, 0, 0.1}, {0.0, 0.255649472, 0.278155156, 0.022505684}, 0.039077578, 1.0);
}

TEST(SitlMixer, LowSideBoostLimitedThenScaled) {
  // T = 0.05: boost limited to 0.025; scale (T + boost)/(T - min) = 0.075/0.1390776.
  expect_outputs({0.15, 0, 0, 0.05}, {0.0, 0.137863419, 0.15, 0.012136581}, 0.025, 0.539267371);
  // T = 0.25, roll 0.5: min -0.2135919, boost 0.125, scale 0.375/0.4635919.
  expect_outputs({0.5, 0, 0, 0.25}, {0.0, 0.689317095, 0.75, 0.060682905}, 0.125, 0.808901057);
}

TEST(SitlMixer, LowSideWithoutRoomAtTheTopCentres) {
  // roll 0.7, T 0.3: min -0.3490287, max 0.9490287, -min > 1 - max: boost = clamp(0.3490287 -
  // 0.0509713/2, 0, 0.15) = 0.15, scale 0.45/0.6490287.
  expect_outputs({0.7, 0, 0, 0.3}, {0.0, 0.82718051, 0.9, 0.07281949}, 0.15, 0.693343763);
}

TEST(SitlMixer, HighSide) {
  // T 0.9, roll 0.15: max 1.0390776, remove 0.0390776 <= 0.4 T.
  expect_outputs({0.15, 0, 0, 0.9}, {0.721844844, 0.977494316, 1.0, 0.744350528}, -0.039077578,
                 1.0);
  // T 0.95, roll 0.3: remove 0.2781552 - 0.05 = 0.2281552 <= 0.38.
  expect_outputs({0.3, 0, 0, 0.95}, {0.443689687, 0.954988632, 1.0, 0.488701055}, -0.228155156,
                 1.0);
  // T 0.8, roll 0.6: max 1.3563103, min 0.2436897 < max - 1: boost -(0.3563103 - 0.2436897)/2,
  // scale (1 - T - boost)/(max - T).
  expect_outputs({0.6, 0, 0, 0.8}, {0.48737937, 0.95852359, 1.0, 0.52885579}, -0.056310313,
                 0.460732629);
}

TEST(SitlMixer, BothSides) {
  // roll 0.6, pitch 0.2, T 0.5: min -0.0312370, max 1.0703170; boost -(0.0703170 - 0.0312370)/2,
  // scale (T + boost)/(T - min).
  expect_outputs({0.6, 0.2, 0, 0.5}, {0.089870608, 0.756672831, 0.992628735, 0.0}, -0.019539988,
                 0.811380003);
  // Inputs clamped first (roll 2 -> 1, T 1.5 -> 1): boost -0.4, scale 0.4/0.9271839.
  expect_outputs({2.0, 0, 0, 1.5}, {0.2, 0.935271568, 1.0, 0.264728432}, -0.4, 0.431413897);
}

TEST(SitlMixer, YawCutBack) {
  const Px4MultirotorMixer mixer;
  MixerStatus st;
  // Low: T 0.1, yaw 0.3: rotor 2 would be -0.2, so yaw becomes 0.1 for all rotors.
  Vec4 c = mixer.mix({0, 0, 0.3, 0.1}, &st);
  EXPECT_TRUE(st.yaw_limit);
  EXPECT_NEAR((c - Vec4(0.2, 0.2, 0.0, 0.0)).norm(), 0.0, 1e-12);
  // High: T 0.9, yaw 0.3: rotor 0 would be 1.2: collective lowered by 0.15 to 0.75, yaw cut to
  // 0.25; rotor 1 then sits at 1.0.
  c = mixer.mix({0, 0, 0.3, 0.9}, &st);
  EXPECT_TRUE(st.yaw_limit);
  EXPECT_NEAR(st.thrust_reduction, 0.15, 1e-12);
  EXPECT_NEAR((c - Vec4(1.0, 1.0, 0.5, 0.5)).norm(), 0.0, 1e-12);
}

TEST(SitlOutputPath, NormalisationAndClamps) {
  const OutputPathParams p;
  EXPECT_NEAR(normalised_thrust(p, 15.7), 0.51, 1e-15);
  EXPECT_NEAR(normalised_thrust(p, 21.7), 0.61, 1e-12);
  EXPECT_EQ(normalised_thrust(p, 40.0), 0.70);
  EXPECT_EQ(normalised_thrust(p, 0.0), 0.25);
  const Vec3 t = normalised_torque(p, Vec3(10.0, -30.0, 1.0));  // J omega_dot = 0.1, -0.3, 0.05
  EXPECT_NEAR(t.x(), 0.1, 1e-15);
  EXPECT_EQ(t.y(), -0.14);
  EXPECT_NEAR(t.z(), 0.05, 1e-15);
  EXPECT_EQ(normalised_torque(p, Vec3(100, 100, 100)), Vec3(0.21, 0.14, 0.15));
}

// The "4w" mixer on the plant's X-45 deg rotors (plant.hpp Mixer: arm 0.165 m, 7.75 N and
// 0.05 N m per rotor at full command): the wrench per unit of each mixer input, from the
// plant's own allocation matrix, against the inferred values of docs/implementation-facts.md,
// "The mixer".
TEST(SitlOutputPath, FourWOnThePlantRotorsGivesTheNotesNumbers) {
  const double f_max = 7.75;
  const dobibs::Mixer plant(0.165, 0.05 / f_max);
  const Px4MultirotorMixer mixer;
  const double T0 = 0.5, h = 0.01;  // unsaturated around mid thrust; the map is affine there
  auto wrench = [&](const MixerInput& in) {
    return plant.wrench(plant_rotor_thrusts(mixer.mix(in), f_max));
  };
  const Vec4 w0 = wrench({0, 0, 0, T0});
  const Vec4 roll = (wrench({h, 0, 0, T0}) - w0) / h;
  const Vec4 pitch = (wrench({0, h, 0, T0}) - w0) / h;
  const Vec4 yaw = (wrench({0, 0, h, T0}) - w0) / h;
  // Closed form: 7.75 (L / sqrt2) sum |roll_i| = 3.0822, 7.75 (L / sqrt2) sum |pitch_i| = 1.8155,
  // 4 * 0.05 = 0.2, 7.75 sum pitch_i = -3.9481, 0.05 sum yaw_i roll_i = -0.0150.
  EXPECT_NEAR(roll[1], 3.08215366, 1e-6);
  EXPECT_NEAR(pitch[2], 1.81552725, 1e-6);
  EXPECT_NEAR(yaw[3], 0.2, 1e-9);
  EXPECT_NEAR(pitch[0], -3.94806386, 1e-6);  // pitch changes the collective (T = sum f)
  EXPECT_NEAR(roll[3], -0.01500379, 1e-7);   // roll leaks into yaw
  // The rounded values docs/implementation-facts.md quotes.
  EXPECT_NEAR(roll[1], 3.08, 0.005);
  EXPECT_NEAR(pitch[2], 1.82, 0.005);
  EXPECT_NEAR(yaw[3], 0.20, 0.005);
  EXPECT_NEAR(pitch[0], -3.95, 0.005);
  // No cross-coupling elsewhere.
  EXPECT_NEAR(roll[0], 0.0, 1e-9);
  EXPECT_NEAR(roll[2], 0.0, 1e-9);
  EXPECT_NEAR(yaw[0], 0.0, 1e-9);
  EXPECT_NEAR(pitch[1], 0.0, 1e-9);
  // Total thrust of the hover command: 4 * 7.75 * 0.5.
  EXPECT_NEAR(w0[0], 15.5, 1e-12);
  // The rotor mapping is the identity (same rotor numbering in PX4 "4w", jMAVSim "x", Plant).
  for (int i = 0; i < 4; ++i) EXPECT_EQ(kPlantRotorOfMixerOutput[i], i);
}

// The clamp at pitch +-0.14 moves the collective by 0.55 N (docs/implementation-facts.md, "The
// mixer").
TEST(SitlOutputPath, PitchClampCollectiveShift) {
  const double f_max = 7.75;
  const dobibs::Mixer plant(0.165, 0.05 / f_max);
  const Px4MultirotorMixer mixer;
  const OutputPathParams p;
  const MixerInput in = output_path(p, 15.7, Vec3(0.0, 1000.0, 0.0));
  EXPECT_EQ(in.pitch, 0.14);
  const double dT = plant.wrench(plant_rotor_thrusts(mixer.mix(in), f_max))[0] -
                    plant.wrench(plant_rotor_thrusts(mixer.mix({0, 0, 0, in.thrust}), f_max))[0];
  EXPECT_NEAR(dT, -0.14 * 3.94806386, 1e-6);
  EXPECT_NEAR(dT, -0.55, 0.005);
}
