#include "dobibs/core/closed_loop.hpp"

namespace dobibs {

Measurement measurement_from_state(const double* y) {
  Measurement m;
  m.p = Eigen::Map<const Vec3>(y + PlantLayout::kP);
  m.v = Eigen::Map<const Vec3>(y + PlantLayout::kV);
  m.R = rotation_from_quat(y + PlantLayout::kQ);
  m.omega = Eigen::Map<const Vec3>(y + PlantLayout::kW);
  return m;
}

ControllerStatus ClosedLoop::derivative(double t, std::span<const double> y,
                                        std::span<double> y_dot, const Measurement* measured,
                                        ControlCommand* cmd_out, ChannelValues* log,
                                        PlantOutputs* plant_out,
                                        const ReferenceSample* reference) const {
  const size_t np = static_cast<size_t>(plant.layout().size());
  const size_t nc = static_cast<size_t>(controller.state_size());
  const Measurement m = measured ? *measured : measurement_from_state(y.data());
  ControlCommand cmd;
  const auto st = controller.evaluate(t, m, reference ? *reference : trajectory.evaluate(t),
                                      y.subspan(np, nc), y_dot.subspan(np, nc), cmd, log);
  plant.derivative(y.first(np), ActuatorInput{cmd.thrust, cmd.torque}, wind, y_dot.first(np),
                   plant_out);
  if (cmd_out) *cmd_out = cmd;
  return st;
}

}  // namespace dobibs
