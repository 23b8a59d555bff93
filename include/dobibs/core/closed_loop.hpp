// The continuous-time closed loop: plant (1) driven by a controller whose states join the
// state vector, y = [plant state; controller state]. Shared by the simulator's right-hand side,
// `dobibs-sim verify` and the error-dynamics tests, so all three check the same function.
#pragma once

#include <span>

#include "dobibs/core/controller.hpp"
#include "dobibs/core/plant.hpp"
#include "dobibs/core/trajectory.hpp"

namespace dobibs {

/// The true state as a measurement (p, v, R, omega read from a plant state).
Measurement measurement_from_state(const double* y);

struct ClosedLoop {
  const Plant& plant;
  const Controller& controller;
  const Trajectory& trajectory;
  Vec3 wind = Vec3::Zero();

  int size() const { return plant.layout().size() + controller.state_size(); }
  /// y' = f(t, y). `measured`, when given, replaces the truth as the controller's input, and
  /// `reference` the trajectory's sample at t (a caller that evaluated it already).
  /// Optional outputs: the command, the controller's log and the plant's logged quantities.
  ControllerStatus derivative(double t, std::span<const double> y, std::span<double> y_dot,
                              const Measurement* measured = nullptr, ControlCommand* cmd = nullptr,
                              ChannelValues* log = nullptr, PlantOutputs* plant_out = nullptr,
                              const ReferenceSample* reference = nullptr) const;
};

}  // namespace dobibs
