// The authors' procedure before switch-on: PX4's cascade flying the take-off
// and the hover through the replica's estimators (sitl/procedure_params.hpp for the options).
// The cascade is the project's px4 controller (core/controllers/px4_controller.hpp) ticked on
// every simulator step; its own allocation gives the rotor thrusts the output module sends
// while the authors' module is in hover mode (mc_att_control's actuator controls, not the
// authors' output path).
#pragma once

#include <memory>

#include "dobibs/core/controller.hpp"
#include "dobibs/core/trajectory.hpp"
#include "dobibs/sitl/procedure_params.hpp"

namespace dobibs::sitl {

/// p_d = p, all derivatives 0: a fixed set-point as a reference sample.
ReferenceSample hold_reference(const Vec3& p);

class Px4Hover {
 public:
  /// `cascade`: a px4 controller whose tick rate is 1 / tick_period (the simulator step).
  Px4Hover(std::unique_ptr<Controller> cascade, const Vec3& hover_point, double rotor_thrust_max,
           double tick_period);
  void init(const Measurement& y);
  /// One tick on the estimate y; the rotor thrusts [N] (plant order) it commands.
  Vec4 step(const Measurement& y);
  ControllerStatus status() const { return status_; }
  long ticks() const { return k_; }
  const Controller& cascade() const { return *cascade_; }

 private:
  std::unique_ptr<Controller> cascade_;
  ReferenceSample ref_;
  double rotor_thrust_max_;
  std::vector<double> x_, x_next_;
  long k_ = 0;  ///< tick index since init (the cascade's loop dividers count from it)
  double h_;
  ControllerStatus status_ = ControllerStatus::kOk;
};

}  // namespace dobibs::sitl
