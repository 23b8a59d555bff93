// One interface for every position controller. A controller is a const function of
// (parameters, time, measurement, reference, its own state) that returns a command, the
// derivative of its state (or, for a discrete law, its next state) and the intermediates worth
// logging. It owns no mutable state: the simulator integrates (continuous mode) or advances
// (sampled mode) the state. Everything the simulator, the trace writer and the CLI need to know
// about a law is declared through this interface (state names, log channels, run guards), so
// none of them knows a controller's layout. Adding a law: docs/adding-a-controller.md.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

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

/// Total thrust u [N] along -b3 and body torque tau in B [N m], in the controller's own model.
struct ControlCommand {
  double thrust = 0.0;
  Vec3 torque = Vec3::Zero();
};

/// A law's model of the vehicle, fully resolved (controller.model, defaulting to the plant's).
struct RigidBodyModel {
  double m = 1.6;            ///< mass [kg]
  Vec3 J{0.03, 0.03, 0.05};  ///< diag inertia [kg m^2]
  double g = 9.81;           ///< gravity [m/s^2]
};
/// controller.model resolved against the plant's vehicle.
RigidBodyModel resolve_model(const ControllerParams& p, const VehicleParams& plant);

/// One logged intermediate of a law: written to the trace as /controller/<name> (a scalar series
/// when size is 1, else size columns) and by eval-controller as <name> or <name>_x.._z.
struct LogChannel {
  std::string name;
  int size = 1;
  std::string unit;
  std::string description;
};

/// The values of a law's log channels at one evaluation, concatenated in declaration order.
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

enum class ControllerStatus { kOk, kNonFiniteInput, kGuardViolated };
const char* to_string(ControllerStatus s);

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string name() const = 0;
  /// Dimension of the controller's own state.
  virtual int state_size() const = 0;
  /// Names of the state components, for outputs ("delta1_x", ..., "u").
  virtual std::vector<std::string> state_names() const = 0;
  /// The intermediates this law logs; evaluate() fills exactly these values.
  virtual std::vector<LogChannel> log_channels() const = 0;
  /// Named constants of the law reported beside its log (eval-controller), e.g. c4.
  virtual std::vector<std::pair<std::string, double>> constants() const { return {}; }
  /// The state at switch-on, given the first measurement.
  virtual void initial_state(double t, const Measurement& y, std::span<double> x0) const = 0;
  /// Evaluate the law. Writes the command, the state update (x' or x(t + h), per
  /// state_update(); size state_size()) and, when log is non-null, the log channels' values.
  /// Never throws; a non-kOk status leaves outputs finite.
  virtual ControllerStatus evaluate(double t, const Measurement& y, const ReferenceSample& ref,
                                    std::span<const double> x, std::span<double> x_update,
                                    ControlCommand& cmd, ControllerLog* log) const = 0;
  /// Project a state onto the admissible set after a discrete update (integrator clamps).
  virtual void project_state(std::span<double> /*x*/) const {}
  virtual StateUpdate state_update() const { return StateUpdate::kDerivative; }
  /// The law's run guards and their values at state x (g.size() == guards().size(), > 0 ok).
  virtual std::vector<RunGuard> guards() const { return {}; }
  virtual void guard_values(std::span<const double> /*x*/, std::span<double> /*g*/) const {}
};

/// Total number of values of a channel list (the size of a ControllerLog).
int log_size(const std::vector<LogChannel>& channels);
/// Column names of a channel list: <name> for a scalar, <name>_x/_y/_z for 3-vectors, else
/// <name>_0 ... (eval-controller's output header).
std::vector<std::string> log_columns(const std::vector<LogChannel>& channels);

/// The factory: the registry's entry for params.type (controller_registry.hpp).
std::unique_ptr<Controller> make_controller(const ControllerParams& params,
                                            const VehicleParams& plant_vehicle);

}  // namespace dobibs
