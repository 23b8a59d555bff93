# Model mismatch: the vehicle is 25% heavier than the controller believes.
#
# The controller's own model (controller.model.mass, .inertia, .gravity) follows the vehicle's
# unless it is set, so `vehicle.mass: 2.0` alone changes the plant *and* the controller, and
# there is no mismatch. Here the plant's mass is 2.0 kg while the controller keeps the paper's
# 1.6 kg: the missing weight, (2.0 - 1.6) * 9.81 = 3.9 N, acts on the law like a constant
# disturbance force, which the integral (IBS) and the observer (DOB-*) are meant to reject.
# The controller's initial thrust u(0) stays at its model's hover value, 1.6 * 9.81 N.
#
#   build/dobibs-sim run configs/examples/mass-mismatch.yaml
#   build/dobibs-sim run configs/examples/mass-mismatch.yaml --set controller.type=bs
#   build/dobibs-sim dump-config configs/examples/mass-mismatch.yaml   # both masses resolved
base: ../paper/scenario.yaml
name: mass-mismatch
vehicle:
  mass: 2.0                   # kg, the plant
controller:
  model:
    mass: 1.6                 # kg, what the law uses (set explicitly: it would follow vehicle.mass)
output: {path: out/mass-mismatch.h5}
