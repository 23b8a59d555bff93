// A PX4-style multicopter cascade (described from PX4-Autopilot's position, attitude and rate
// controllers and its control allocator; facts in docs/baselines.md, nothing copied):
//   position P -> velocity PID (acceleration out, D on the low-passed derivative of the measured
//   velocity) -> thrust vector (hover-thrust normalisation, tilt limit, vertical-first saturation
//   with a horizontal margin, anti-windup) -> attitude set-point from body z and heading ->
//   quaternion attitude P (reduced attitude first, yaw weighted) -> body-rate PID (integral
//   limits, D low-pass, integral frozen where the allocation saturates) -> normalised torque and
//   thrust -> this frame's rotors (allocation with PX4's desaturation).
// Each loop runs at its own rate: the rate loop at every tick (controller.rate, 400 Hz in PX4),
// attitude and position every round(rate / controller.loop_rates.*) ticks; a loop's output is
// held between its runs (zero-order hold). The law is discrete: evaluate() writes its next state
// (StateUpdate::kNextState). A tick's index is round(t * rate) (ticks are at k / rate).
// NED, body FRD, thrust along -b3: the normalised thrust vector thr points up (thr_z < 0).
#pragma once

#include <array>

#include "dobibs/core/controller.hpp"
#include "dobibs/core/controllers/px4_params.hpp"

namespace dobibs {

/// The cascade's state: integrators, filters and the held outputs of the slower loops.
struct Px4State {
  static constexpr int kVelInt = 0;      ///< velocity integrator (m/s^2, or thrust in v1.5 mode)
  static constexpr int kVelPrev = 3;     ///< measured velocity at the last position-loop run
  static constexpr int kVelDot = 6;      ///< low-passed derivative of the measured velocity
  static constexpr int kThrSp = 9;       ///< held normalised thrust vector set-point (N frame)
  static constexpr int kRateSp = 12;     ///< held body-rate set-point [rad/s]
  static constexpr int kRateInt = 15;    ///< rate integrator (normalised torque)
  static constexpr int kRatePrev = 18;   ///< body rate at the last tick
  static constexpr int kRateDot = 21;    ///< low-passed body-rate derivative
  static constexpr int kYawTorque = 24;  ///< low-passed yaw torque
  static constexpr int kSize = 25;
};

/// What a position-loop run computes.
struct Px4PositionOut {
  Vec3 vel_sp, acc_sp, thr_sp, vel_int, vel_dot;
};
/// What the allocation computes from normalised collective thrust and torque.
struct Px4Allocation {
  Vec4 motors;                      ///< normalised rotor thrusts in [0, 1]
  double thrust = 0.0;              ///< delivered collective (normalised)
  Vec3 torque;                      ///< delivered normalised torque
  std::array<int, 3> saturation{};  ///< per axis: +1 cannot go higher, -1 lower, 0 free
};

class Px4Controller final : public Controller {
 public:
  Px4Controller(const Px4Params& p, const RigidBodyModel& model, double arm_length,
                double tick_rate, double position_rate, double attitude_rate);

  std::string name() const override { return "PX4"; }
  std::vector<std::pair<std::string, double>> constants() const override;
  void initial_state(double t, const Measurement& y, std::span<double> x0) const override;
  /// Also sets the command's rotor set-points (the allocation's normalised rotor thrusts).
  ControllerStatus evaluate(double t, const Measurement& y, const ReferenceSample& ref,
                            std::span<const double> x, std::span<double> x_next,
                            ControlCommand& cmd, ChannelValues* log) const override;
  StateUpdate state_update() const override { return StateUpdate::kNextState; }

  /// One position/velocity-loop run (period h_pos) from the state x.
  Px4PositionOut position_loop(const Measurement& y, const ReferenceSample& ref,
                               std::span<const double> x) const;
  /// Attitude set-point from the thrust vector's body z and the heading.
  Mat3 attitude_setpoint(const Vec3& thr_sp) const;
  /// Quaternion attitude P: body-rate set-point from the attitude and its set-point.
  Vec3 attitude_loop(const Mat3& R, const Mat3& R_sp) const;
  /// Normalised (collective, torque) to rotors, with PX4's desaturation when enabled.
  Px4Allocation allocate(double thrust, const Vec3& torque) const;
  /// Physical thrust [N] and torque [N m] of normalised rotor thrusts on this frame.
  ControlCommand wrench(const Vec4& motors) const;
  double hover_thrust() const { return hover_; }
  int position_divider() const { return n_pos_; }
  int attitude_divider() const { return n_att_; }

 private:
  void velocity_to_acceleration_thrust(const Vec3& vel_sp, const Vec3& acc_ff, const Measurement& y,
                                       const Vec3& vel_dot, const Vec3& vel_int,
                                       Px4PositionOut& o) const;
  void velocity_to_thrust_v15(const Vec3& vel_sp, const Measurement& y, const Vec3& vel_dot,
                              const Vec3& vel_int, Px4PositionOut& o) const;
  /// Body-rate PID; writes the torque and the next integrator given the allocation's saturation.
  Vec3 rate_torque(const Vec3& rate_sp, const Vec3& omega, const Vec3& omega_dot,
                   const Vec3& rate_int) const;
  Vec3 next_rate_integral(const Vec3& rate_sp, const Vec3& omega, const Vec3& rate_int,
                          const std::array<int, 3>& saturation) const;

  Px4Params p_;
  RigidBodyModel model_;
  double h_;           ///< tick period [s]
  int n_pos_, n_att_;  ///< ticks per position / attitude run
  double hover_;       ///< normalised hover thrust
  Mat4 mix_;           ///< normalised (T, roll, pitch, yaw) -> normalised rotor thrusts
  Mat4 effect_;        ///< its inverse: rotors -> (T, roll, pitch, yaw)
  Mat4 mixer_;         ///< rotor thrusts [N] -> (T [N], tau [N m])
  Vec3 rate_p_, rate_i_, rate_d_, rate_ff_, rate_int_lim_, rate_max_, att_p_;
  struct LogIds {
    ChannelId<3> thr_sp, vel_int, rate_sp, rate_int, torque_sp;
    ChannelId<4> motors;
    ChannelId<3> saturation, vel_prev, vel_dot, rate_prev, rate_dot;
    ChannelId<1> yaw_torque;
  } ids_;
};

std::unique_ptr<Controller> make_px4_controller(const ControllerParams& p,
                                                const VehicleParams& plant);

}  // namespace dobibs
