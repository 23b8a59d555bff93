// One interface for every position controller. A controller is a const function of
// (parameters, time, measurement, reference, its own state) that returns a command, the
// derivative of its state and the intermediates worth logging. It owns no mutable state:
// the simulator integrates (continuous mode) or advances (sampled mode) the state.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "dobibs/core/scenario.hpp"
#include "dobibs/core/trajectory.hpp"

namespace dobibs {

/// What the controller sees: a measurement (or estimate) of the full state.
struct Measurement {
  Vec3 p;       ///< position in N [m]
  Vec3 v;       ///< velocity in N [m/s]
  Mat3 R;       ///< attitude R_NB
  Vec3 omega;   ///< body rate in B [rad/s]
};

/// Total thrust u [N] along -b3 and body torque tau in B [N m], in the controller's own model.
struct ControlCommand {
  double thrust = 0.0;
  Vec3 torque = Vec3::Zero();
};

/// Intermediates of the backstepping family (zero where a controller does not have them).
struct ControllerLog {
  Vec3 d_hat = Vec3::Zero();     ///< disturbance estimate d_f^ [N], eq. (2a)
  Vec3 z = Vec3::Zero();         ///< observer state z_df [N], eq. (2b)
  std::array<Vec3, 5> delta{};   ///< delta1 [m s], delta2 [m], delta3 [N s], delta4 [N], delta5 [N/s]
  std::array<Vec3, 4> alpha{};   ///< alpha1 [m], alpha2 [m/s], alpha3 [N], alpha4 [N/s]
  Vec3 beta = Vec3::Zero();      ///< beta [N/s], estimate of alpha3'
  Vec3 beta_dot_hat = Vec3::Zero();    ///< beta'_hat [N/s^2] (errata appendix)
  Vec3 alpha4_dot_hat = Vec3::Zero();  ///< alpha4'_hat [N/s^2], eq. (8)
  Vec3 omega_dot = Vec3::Zero(); ///< assigned body angular acceleration [rad/s^2], eq. (10)
  double u = 0.0;                ///< thrust state [N]
  double u_dot = 0.0;            ///< eq. (7) [N/s]
  double V5 = 0.0;               ///< Lyapunov function 0.5 sum ||delta_i||^2
};

enum class ControllerStatus { kOk, kNonFiniteInput, kThrustNonPositive };
const char* to_string(ControllerStatus s);

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string name() const = 0;
  /// Dimension of the controller's own state.
  virtual int state_size() const = 0;
  /// Names of the state components, for outputs ("delta1_x", ..., "u").
  virtual std::vector<std::string> state_names() const = 0;
  /// The state at switch-on, given the first measurement.
  virtual void initial_state(double t, const Measurement& y, std::span<double> x0) const = 0;
  /// Evaluate the law. Writes the command, the state derivative (size state_size()) and, when
  /// log is non-null, the intermediates. Never throws; a non-kOk status leaves outputs finite.
  virtual ControllerStatus evaluate(double t, const Measurement& y, const ReferenceSample& ref,
                                    std::span<const double> x, std::span<double> x_dot,
                                    ControlCommand& cmd, ControllerLog* log) const = 0;
  /// Project a state onto the admissible set after a discrete update (integrator clamps).
  virtual void project_state(std::span<double> /*x*/) const {}
};

/// The factory: every controller type named in a config.
std::unique_ptr<Controller> make_controller(const ControllerParams& params,
                                            const VehicleParams& plant_vehicle);

}  // namespace dobibs
