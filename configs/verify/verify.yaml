# The setting of Theorem 1: continuous-time control, ideal actuators (T = u, tau_b = tau),
# exact full-state measurements, no wind, a constant force d_f. Used by `dobibs-sim verify`
# (which also has these settings built in) and the error-dynamics tests.
base: ../paper/scenario.yaml
name: verify
duration: 10
actuator: {model: ideal}
disturbance: {model: constant, force: [0, -0.45, -5]}
wind: {model: none}
sensors:
  position: {noise_std: [0, 0, 0], rate: 0, delay: 0}
  velocity: {noise_std: [0, 0, 0], rate: 0, delay: 0}
  attitude: {noise_std: [0, 0, 0], rate: 0, delay: 0}
  body_rate: {noise_std: [0, 0, 0], rate: 0, delay: 0}
controller: {mode: continuous}
integrator: {method: adams, rtol: 1e-12, atol: 1e-12}  # as the built-in verify settings
output: {rate: 20, path: out/verify.h5}
limits: {ground_z: null}
metrics: {window_start: 5}
