#include "dobibs/sim/sitl_hook.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include "dobibs/core/closed_loop.hpp"

namespace dobibs {

std::unique_ptr<SitlHook> SitlHook::make(const Scenario& sc) {
  if (!sc.sitl.enabled) return nullptr;
  return std::make_unique<SitlHook>(sc);
}

namespace {

/// PX4's cascade of the procedure: the px4 controller ticked on every simulator step (rate and
/// attitude loops at 1 / sim_step), the position loop at procedure.position_rate, the model's
/// mass and g as the law's (the hover thrust m g / (4 T_max) it normalises with).
std::unique_ptr<Controller> make_hover_cascade(const Scenario& sc) {
  if (!sc.sitl.procedure.enabled) return nullptr;
  ControllerParams cp = sc.controller;
  cp.select(ControllerParams::Type::kPX4);
  cp.mode = ControllerParams::Mode::kSampled;
  cp.px4() = sc.sitl.procedure.px4;
  cp.rate = 1.0 / sitl::resolved_pipeline(sc.sitl).sim_step;
  cp.loop_rates.position = sc.sitl.procedure.position_rate;
  cp.loop_rates.attitude = cp.rate;
  return make_controller(cp, sc.vehicle);
}

}  // namespace

SitlHook::SitlHook(const Scenario& sc)
    : flown_(sc.sitl.code.enabled), procedure_(sc.sitl.procedure) {
  ControllerParams cp = sc.controller;
  // The authors' code divides by whatever u it holds (2019: 2-4 N, negative for large upward
  // errors); the torque clamps decide. Only the paper's law stops at u_min.
  BacksteppingParams* bs = std::get_if<BacksteppingParams>(&cp.law);
  if (flown_ && bs) bs->min_thrust = -std::numeric_limits<double>::infinity();
  auto law = make_controller(cp, sc.vehicle);
  const double mass = sc.controller.model.mass.value_or(sc.vehicle.mass);
  replica_ = std::make_unique<sitl::SitlReplica>(
      sc.sitl, derive_seed(sc.seed, "sitl"), std::move(law), make_trajectory(sc.trajectory),
      bs ? bs->gains.k_df : 0.0, mass, make_hover_cascade(sc));
}

double SitlHook::start_time() const { return procedure() ? -procedure_.hover_duration : 0.0; }

Vec3 SitlHook::start_position(const Vec3& scenario_initial) const {
  if (!procedure()) return scenario_initial;
  if (procedure_.start) return *procedure_.start;
  const Vec3& h = procedure_.hover_point;
  return {h.x(), h.y(), -procedure_.start_height};
}

ReferenceSample SitlHook::reference(double t, const Trajectory& traj) const {
  if (!procedure()) return traj.evaluate(t);
  if (!replica_->switched_on()) return sitl::hold_reference(procedure_.hover_point);
  return traj.evaluate(t - replica_->switch_on_time());
}

sitl::SensorTruth SitlHook::truth(const Plant& plant, const double* y, const Vec3& wind) const {
  const Measurement m = measurement_from_state(y);
  std::vector<double> dx(static_cast<std::size_t>(plant.layout().size()));
  plant.derivative_rotors({y, dx.size()}, replica_->rotor_commands(), wind, dx);
  sitl::SensorTruth s;
  s.p_N = m.p;
  s.v_N = m.v;
  s.a_N = Eigen::Map<const Vec3>(dx.data() + PlantLayout::kV);
  s.R_NB = m.R;
  s.omega_B = m.omega;
  return s;
}

void SitlHook::init(double t0, const Plant& plant, const double* y, const Vec3& wind) {
  replica_->init(t0, truth(plant, y, wind));
}

ControllerStatus SitlHook::advance(double t, const Plant& plant, const double* y,
                                   const Vec3& wind) {
  replica_->advance(t, truth(plant, y, wind));
  return replica_->status();
}

}  // namespace dobibs
