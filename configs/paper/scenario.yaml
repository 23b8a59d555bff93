# The paper's Section 4 scenario as its text states it (Moeini et al., "Disturbance
# Observer-Based Integral Backstepping Control for UAVs"), flown by DOB-IBS at 250 Hz with
# zero-order hold. Everything not in the text (sensors) uses jMAVSim's defaults
# (docs/implementation-facts.md). `dobibs-sim run` with no file runs the same.
name: paper
seed: 1
duration: 60                  # s
vehicle: ../vehicles/anclq2.yaml
actuator:
  model: rotors               # x mixer, per-rotor saturation, first-order lag
  time_constant: 0.005        # s, "low-pass filter with time constant of 5 ms"
  max_rotor_thrust: 7.75      # N
  max_reaction_torque: 0.05   # N m at full command
  thrust_scale: 1             # no thrust-map error in the text's model
  thrust_bias: 0
disturbance:
  model: linear_drag          # eq. (13): d_f = c (w - v)
  linear_coefficient: 0.03    # N s/m
wind:
  model: ou                   # dw/dt = -w/tau + W/tau + nu, exact discretisation
  mean: [0, -15, 0]           # W, m/s
  time_constant: 2            # tau, s
  sigma: [6, 8, 0]            # stationary std per axis, m/s
  step: 0.004                 # s
sensors:                      # jMAVSim-like: GPS position 50 Hz / 40 ms, IMU-grade attitude/rate
  position: {noise_std: [0.01, 0.01, 0.01], rate: 50, delay: 0.04}
  velocity: {noise_std: [0, 0, 0], rate: 50, delay: 0.04}
  attitude: {noise_std: [0.001, 0.001, 0.001], rate: 250, delay: 0}
  body_rate: {noise_std: [0.001, 0.001, 0.001], rate: 250, delay: 0}
controller:
  type: dob_ibs
  mode: sampled               # zero-order hold at `rate`
  rate: 250                   # Hz
  discretisation: forward_euler
  gains: {k1: 4, k2: 4, k3: 4, k4: 4, k5: 4, k_df: 0.5}
trajectory:
  type: figure8               # p_d = [A sin(theta) + 1, B sin(2 theta), -0.85]
  A: 1.5
  B: 0.75
  center: [1, 0, -0.85]
  period_start: 20            # T ramps from 20 s ...
  period_end: 12              # ... to 12 s ...
  ramp_duration: 8            # ... over the first 8 s
initial:
  position: [0.5, 0.5, -1]    # hover
integrator:                   # docs/integrator-study.md
  method: dp54                # ARKODE explicit Dormand-Prince 5(4), restarted at each tick
  rtol: 1e-4
  atol: 1e-6                  # p [m], v [m/s], q, omega [rad/s], controller states
  atol_rotor: 1e-4            # rotor thrusts [N]
output:
  rate: 100                   # trace samples per second
  path: out/paper.h5
metrics:
  window_start: 20            # steady-state RMSE window [20 s, end]
