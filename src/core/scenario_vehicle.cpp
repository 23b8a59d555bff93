// The vehicle a scenario flies: vehicle.* (mass, inertia, layout or rotors, motor, aero) and
// actuator.* (rotor defaults, allocation, thrust map) resolved into a VehicleModel.
#include <cmath>
#include <string>

#include "dobibs/core/plant.hpp"
#include "dobibs/core/scenario.hpp"

namespace dobibs {

namespace {

/// `over`'s set fields on top of `base`.
RotorSpec overlay(RotorSpec base, const RotorSpec& over) {
  auto set = [](auto& to, const auto& from) {
    if (from) to = from;
  };
  set(base.position, over.position);
  set(base.axis, over.axis);
  if (!over.spin.empty()) base.spin = over.spin;
  set(base.max_thrust, over.max_thrust);
  set(base.min_thrust, over.min_thrust);
  set(base.max_speed, over.max_speed);
  set(base.min_speed, over.min_speed);
  set(base.torque_ratio, over.torque_ratio);
  set(base.thrust_coefficient, over.thrust_coefficient);
  set(base.torque_coefficient, over.torque_coefficient);
  set(base.time_constant, over.time_constant);
  set(base.time_constant_down, over.time_constant_down);
  return base;
}

/// A thrust limit given as a thrust or as a rotor speed (T = k_f omega^2), not both.
void limit(double& out, const std::optional<double>& thrust, const std::optional<double>& speed,
           double k_f, const std::string& name, const char* thrust_key, const char* speed_key) {
  if (thrust && speed)
    throw VehicleError(name + ": expected " + thrust_key + " or " + speed_key + ", not both");
  if (thrust) out = *thrust;
  if (speed) {
    if (!(k_f > 0.0))
      throw VehicleError(name + "." + speed_key + ": expected thrust_coefficient (k_f > 0) with " +
                         "a rotor speed limit (T = k_f omega^2)");
    out = k_f * *speed * *speed;
  }
}

/// `spec` on top of `r` (the actuator section's rotor); `name` names it in errors.
RotorParams apply(RotorParams r, const RotorSpec& spec, const std::string& name) {
  if (spec.position) r.position = *spec.position;
  if (spec.axis) {
    const double n = spec.axis->norm();
    if (!(n > 0.0)) throw VehicleError(name + ".axis: expected a non-zero direction");
    r.axis = *spec.axis / n;
  }
  if (spec.spin == "ccw")
    r.spin = 1;
  else if (spec.spin == "cw")
    r.spin = -1;
  else if (!spec.spin.empty())
    throw VehicleError(name + ".spin: expected one of ccw, cw, got '" + spec.spin + "'");
  if (spec.thrust_coefficient) r.thrust_coefficient = *spec.thrust_coefficient;
  const double k_f = r.thrust_coefficient;
  limit(r.max_thrust, spec.max_thrust, spec.max_speed, k_f, name, "max_thrust", "max_speed");
  limit(r.min_thrust, spec.min_thrust, spec.min_speed, k_f, name, "min_thrust", "min_speed");
  if (spec.torque_ratio && spec.torque_coefficient)
    throw VehicleError(name + ": expected torque_ratio or torque_coefficient, not both");
  if (spec.torque_ratio) r.torque_ratio = *spec.torque_ratio;
  if (spec.torque_coefficient) {
    if (!(k_f > 0.0))
      throw VehicleError(name + ".torque_coefficient: expected thrust_coefficient (k_f > 0) " +
                         "with it (c = k_m / k_f)");
    r.torque_ratio = *spec.torque_coefficient / k_f;
  }
  if (spec.time_constant) r.time_constant = *spec.time_constant;
  if (spec.time_constant_down) r.time_constant_down = *spec.time_constant_down;
  return r;
}

}  // namespace

VehicleModel resolve_vehicle(const Scenario& s) {
  const VehicleParams& vp = s.vehicle;
  const ActuatorParams& a = s.actuator;
  VehicleModel v = paper_vehicle(vp, a);
  if (!vp.geometry) return v;

  if (vp.inertia_tensor) v.inertia = *vp.inertia_tensor;
  if (a.model == ActuatorParams::Model::kRotors) v.motor = vp.motor.model;
  v.aero = vp.aero;
  const RotorParams actuator_rotor = v.rotors.front();
  if (vp.rotors.empty()) {
    v.rotors =
        layout_rotors(vp.layout, vp.arm_length, apply(actuator_rotor, vp.rotor, "vehicle.rotor"));
    return v;
  }
  // A rotor's own fields over the defaults, then resolved once (k_f may come from either).
  v.rotors.clear();
  for (std::size_t i = 0; i < vp.rotors.size(); ++i) {
    const std::string name = "vehicle.rotors[" + std::to_string(i) + "]";
    const RotorSpec& own = vp.rotors[i];
    if (!own.position) throw VehicleError(name + ".position: expected the hub position [m] in B");
    if (own.spin.empty()) throw VehicleError(name + ".spin: expected ccw or cw");
    v.rotors.push_back(apply(actuator_rotor, overlay(vp.rotor, own), name));
  }
  return v;
}

Plant make_plant(const Scenario& s) {
  if (!s.vehicle.geometry) return Plant(s.vehicle, s.actuator, s.disturbance);
  return Plant(resolve_vehicle(s), s.disturbance);
}

}  // namespace dobibs
