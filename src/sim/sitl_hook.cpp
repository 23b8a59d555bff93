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

SitlHook::SitlHook(const Scenario& sc) : flown_(sc.sitl.code.enabled) {
  ControllerParams cp = sc.controller;
  // The authors' code divides by whatever u it holds (2019: 2-4 N, negative for large upward
  // errors); the torque clamps decide. Only the paper's law stops at u_min.
  BacksteppingParams* bs = std::get_if<BacksteppingParams>(&cp.law);
  if (flown_ && bs) bs->min_thrust = -std::numeric_limits<double>::infinity();
  auto law = make_controller(cp, sc.vehicle);
  const double mass = sc.controller.model.mass.value_or(sc.vehicle.mass);
  replica_ = std::make_unique<sitl::SitlReplica>(sc.sitl, derive_seed(sc.seed, "sitl"),
                                                 std::move(law), make_trajectory(sc.trajectory),
                                                 bs ? bs->gains.k_df : 0.0, mass);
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
