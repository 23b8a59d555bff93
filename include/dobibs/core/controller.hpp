// One interface for every position controller. A controller is a const function of
// (parameters, time, measurement, reference, its own state) that returns a command, the
// derivative of its state (or, for a discrete law, its next state) and, when asked, the
// intermediates worth logging. It owns no mutable state: the control loop integrates
// (continuous mode) or advances (sampled mode) the state. A law declares its state and its log
// once, when it is built, as channel layouts (core/channels.hpp): names, sizes, units and offsets
// come from that one declaration, and the loop checks every log a law writes against it.
// Adding a law: docs/adding-a-controller.md.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "dobibs/core/channels.hpp"
#include "dobibs/core/scenario.hpp"
#include "dobibs/core/trajectory.hpp"

namespace dobibs {

/// What the controller sees: a measurement (or estimate) of the full state.
struct Measurement {
  Vec3 p;      ///< position in N [m]
  Vec3 v;      ///< velocity in N [m/s]
  Mat3 R;      ///< attitude R_NB
  Vec3 omega;  ///< body rate in B [rad/s]
};

/// Per-rotor set-points of a law that allocates its own rotors (PX4's cascade), normalised to
/// each rotor's full thrust (0 off, 1 full), in the plant's rotor order.
struct RotorSetpoints {
  static constexpr int kMax = 12;
  int count = 0;  ///< 0: the law leaves the allocation to the actuator model
  std::array<double, kMax> value{};
};

/// What a law commands. Every law sets the collective and the torques (what the plant's own
/// allocation turns into rotor thrusts); the optional fields carry what a downstream stage may
/// use instead: the angular acceleration a law assigns (the authors' SITL output stage sends
/// J omega_dot) and the rotor set-points of a law with its own allocation.
struct ControlCommand {
  double thrust = 0.0;                       ///< collective u [N] along -b3
  Vec3 torque = Vec3::Zero();                ///< tau [N m] in B, in the law's own model
  std::optional<Vec3> angular_acceleration;  ///< omega_dot [rad/s^2] in B, e.g. eq. (10)
  RotorSetpoints rotors;
};

/// A law's model of the vehicle, fully resolved (controller.model, defaulting to the plant's).
struct RigidBodyModel {
  double m = 1.6;            ///< mass [kg]
  Vec3 J{0.03, 0.03, 0.05};  ///< diag inertia [kg m^2]
  double g = 9.81;           ///< gravity [m/s^2]
};
/// controller.model resolved against the plant's vehicle.
RigidBodyModel resolve_model(const ControllerParams& p, const VehicleParams& plant);

/// The values of a law's log channels at one sample, concatenated in declaration order (what a
/// trace sample holds).
using ControllerLog = std::vector<double>;

/// A condition a law needs to stay defined (e.g. the backstepping laws divide by u > 0). Its
/// value is a function of the controller's state, positive while the condition holds; the
/// simulator ends the run (status controller_guard) when it reaches zero: a root function in
/// continuous mode, a check at each tick in sampled mode.
struct RunGuard {
  std::string name;         ///< e.g. "thrust_positive"
  std::string description;  ///< why the run ended, e.g. "thrust state u <= u_min"
};

/// How the law's own state advances when it is sampled (a control-loop tick of period h).
///  - kDerivative: evaluate() writes x'; the loop discretises it (forward Euler or AB2), and the
///    law can also run continuously with its states in the integrator.
///  - kNextState: evaluate() writes x(t + h) directly (filters, held set-points, multi-rate
///    loops); such a law only runs sampled, at the tick period it was built with.
enum class StateUpdate { kDerivative, kNextState };

/// kLawError: the law itself failed (a plug-in returned an error or numbers the host refuses);
/// Controller::error_message() says why, and the run ends with status controller_error.
enum class ControllerStatus { kOk, kNonFiniteInput, kGuardViolated, kLawError };
const char* to_string(ControllerStatus s);

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string name() const = 0;

  /// The law's own state (integrators, filters, held outputs), declared when it is built.
  const ChannelLayout& state_layout() const { return state_; }
  /// The intermediates the law logs; evaluate() writes every one of them when asked to.
  const ChannelLayout& log_layout() const { return log_; }
  int state_size() const { return state_.size(); }
  /// Names of the state components ("delta1_x", ..., "u"): state_layout().columns().
  std::vector<std::string> state_names() const { return state_.columns(); }
  const std::vector<Channel>& log_channels() const { return log_.channels(); }

  /// Named constants of the law reported beside its log (eval-controller), e.g. c4.
  virtual std::vector<std::pair<std::string, double>> constants() const { return {}; }
  /// The state at switch-on, given the first measurement.
  virtual void initial_state(double t, const Measurement& y, std::span<double> x0) const = 0;
  /// Evaluate the law at state x (x.size() == state_size()). Writes the command, the state
  /// update (x' or x(t + h), per state_update(); x_update.size() == state_size()) and, when
  /// log is non-null, every channel of log_layout() (the caller has called log->begin() and
  /// checks log->complete() afterwards). Never throws; a non-kOk status leaves the outputs
  /// finite (a law that returns before computing its log writes zeros: set_all_zero()).
  virtual ControllerStatus evaluate(double t, const Measurement& y, const ReferenceSample& ref,
                                    std::span<const double> x, std::span<double> x_update,
                                    ControlCommand& cmd, ChannelValues* log) const = 0;
  /// Project a state onto the admissible set after a discrete update (integrator clamps).
  virtual void project_state(std::span<double> /*x*/) const {}
  virtual StateUpdate state_update() const { return StateUpdate::kDerivative; }
  /// The law's run guards and their values at state x (g.size() == guards().size(), > 0 ok).
  virtual std::vector<RunGuard> guards() const { return {}; }
  virtual void guard_values(std::span<const double> /*x*/, std::span<double> /*g*/) const {}
  /// Why the last evaluate() returned kLawError ("" for a law that never does).
  virtual std::string error_message() const { return {}; }

 protected:
  /// Filled by the law's constructor (ChannelLayout::add), fixed afterwards.
  ChannelLayout state_, log_;
};

/// std::logic_error for a law that broke its declaration (a log channel left unwritten or
/// written with another size): names the law and the channel.
[[noreturn]] void log_contract_violation(const Controller& law, const ChannelValues& log);

/// The factory: the registry's entry for params.type (controller_registry.hpp).
std::unique_ptr<Controller> make_controller(const ControllerParams& params,
                                            const VehicleParams& plant_vehicle);

/// A factory of laws in place of the registry's (a law built outside the configuration, e.g.
/// from Python); it is called once per law a run needs.
using ControllerFactory =
    std::function<std::unique_ptr<Controller>(const ControllerParams&, const VehicleParams&)>;

}  // namespace dobibs
