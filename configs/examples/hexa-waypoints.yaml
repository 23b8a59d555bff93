# A hexacopter (hexa_x, 0.25 m arms, 2.0 kg, the paper's rotors) through five waypoints on a
# minimum-snap path with times allocated from an average speed,; the paper's
# wind and sensors, DOB-IBS at 250 Hz. docs/vehicles.md, docs/references.md.
base: ../paper/scenario.yaml
name: hexa-waypoints
duration: 30
vehicle:
  mass: 2.0                     # kg
  inertia: [0.045, 0.045, 0.08] # kg m^2
  gravity: 9.81
  layout: hexa_x                # six rotors, PX4's table, alternating spins
  arm_length: 0.25              # m
  motor: {model: thrust_lag}    # the actuator section's rotors: 7.75 N, 5 ms lag
wind: {model: ou, mean: [0, -5, 0], sigma: [2, 2, 0]}
trajectory:
  type: min_snap
  waypoints:                    # N frame (NED) [m]
    - [0.5, 0.5, -1.0]
    - [2.0, 1.0, -1.5]
    - [3.0, -1.0, -2.0]
    - [1.0, -2.0, -1.5]
    - [0.0, 0.0, -1.0]
  speed: 0.6                    # m/s average: the times are |p_k+1 - p_k| / speed
metrics: {window_start: 2}
output: {path: out/hexa-waypoints.h5}
