#include "dobibs/sitl/procedure.hpp"

#include <stdexcept>
#include <string>

#include "dobibs/core/trajectory.hpp"
#include "dobibs/sitl/authors_code.hpp"

namespace dobibs::sitl {

ReferenceSample hold_reference(const Vec3& p) { return Hover(HoverParams{p}).evaluate(0.0); }

Px4Hover::Px4Hover(std::unique_ptr<Controller> cascade, const Vec3& hover_point,
                   double rotor_thrust_max, double tick_period)
    : cascade_(std::move(cascade)),
      ref_(hold_reference(hover_point)),
      rotor_thrust_max_(rotor_thrust_max),
      h_(tick_period) {
  if (cascade_->state_update() != StateUpdate::kNextState)
    throw std::invalid_argument("Px4Hover: the cascade must be a discrete (next-state) law");
  x_.assign(static_cast<std::size_t>(cascade_->state_size()), 0.0);
  x_next_ = x_;
}

void Px4Hover::init(const Measurement& y) {
  cascade_->initial_state(0.0, y, x_);
  k_ = 0;
  status_ = ControllerStatus::kOk;
}

Vec4 Px4Hover::step(const Measurement& y) {
  // Tick k at t = k h: the position loop runs on the ticks its divider selects, counted from
  // the start of the procedure.
  ControlCommand cmd;
  const ControllerStatus st =
      cascade_->evaluate(static_cast<double>(k_) * h_, y, ref_, x_, x_next_, cmd, nullptr);
  ++k_;
  if (st != ControllerStatus::kOk) {
    if (status_ == ControllerStatus::kOk) status_ = st;
    return Vec4::Zero();
  }
  if (cmd.rotors.count != 4)
    throw std::logic_error("Px4Hover: the cascade commanded " + std::to_string(cmd.rotors.count) +
                           " rotor set-points, not the quadrotor's 4");
  x_.swap(x_next_);
  cascade_->project_state(x_);
  Vec4 f;
  for (int i = 0; i < 4; ++i)
    f[i] = rotor_thrust_max_ * cmd.rotors.value[static_cast<std::size_t>(i)];
  return f;
}

// AuthorsCodeLaw's hover mode (declared in authors_code.hpp; here with the rest of the
// procedure): one loop with the module not active, so that integrator_reset and observer_gate
// act as they do before switch-on (docs/sitl-code-as-flown.md §4).
AuthorsCodeOutput AuthorsCodeLaw::hover_step(double t, double dt, const Measurement& y,
                                             const ReferenceSample& ref) {
  const bool was_active = active_;
  active_ = false;
  AuthorsCodeOutput out = p_.enabled ? flown_step(t, dt, y, ref) : paper_step(t, dt, y, ref);
  active_ = was_active;
  return out;
}

void AuthorsCodeLaw::set_thrust_state(double u) {
  if (i_u_ < 0) return;  // a law without the thrust state u starts from its own state
  x_[static_cast<std::size_t>(i_u_)] = u;
  u_next_ = u;
}

}  // namespace dobibs::sitl
