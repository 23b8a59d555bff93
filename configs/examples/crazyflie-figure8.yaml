# The paper's figure-8 flown by a Crazyflie 2.x (RotorPy's parameters: 30 g, rotor-speed motors
# with a 72 ms time constant, rotor drag and induced inflow). The disturbance is scaled to the
# vehicle: the paper's drag coefficient times the mass ratio (0.03 x 0.03 / 1.6 N s/m), so that
# the acceleration per m/s of relative wind is the paper's; the wind is a 3 m/s mean with 1 m/s
# gusts (the paper's 15 m/s would exceed what the rotor drag of a 30 g vehicle can fly in).
# Sweep of the six laws with paired seeds: configs/examples/crazyflie-laws.yaml.
base: ../paper/scenario.yaml
name: crazyflie-figure8
duration: 40
vehicle: ../vehicles/crazyflie2.yaml
disturbance: {model: linear_drag, linear_coefficient: 5.625e-4}
wind: {model: ou, mean: [0, -3, 0], sigma: [1, 1, 0], time_constant: 2}
metrics: {window_start: 20}
output: {path: out/crazyflie-figure8.h5}
