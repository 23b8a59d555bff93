# Reproduction study (docs/reproduction.md): the paper's text model, then one effect of the
# authors' PX4/jMAVSim SITL set-up at a time, then all together. Parameters are the facts in
# docs/implementation-facts.md. No per-controller tuning: gains 4 and 0.5 throughout.
# The two baselines (not in the paper; docs/baselines.md) fly the same scenarios on the same
# paired seeds with their default gains, as in configs/paper/table1-baselines.yaml. A scenario's
# backstepping-only keys (controller.yaw, controller.clamps) do not apply to them (the type
# switch drops them, docs/configuration.md); the PX4 cascade is a discrete law and runs sampled
# at the scenario's rate in text-continuous too.
name: reproduction
controllers: [bs, dob_bs, ibs, dob_ibs, se3, px4]
per_controller:
  se3: {actuator.allocation: thrust_priority}
  px4: {controller.mode: sampled}
paired: {reference: dob_ibs}
seeds: 10
base_seed: 2020
output: results/reproduction
paper_rmse: {BS: 0.26645, DOB-BS: 0.14387, IBS: 0.088845, DOB-IBS: 0.052095}
scenarios:
  # (1) The text's model, in the theorem's loop: continuous control, exact state, no noise.
  - name: text-continuous
    file: scenario.yaml
    set:
      controller.mode: continuous
      sensors:
        position: {noise_std: [0, 0, 0], rate: 0, delay: 0}
        velocity: {noise_std: [0, 0, 0], rate: 0, delay: 0}
        attitude: {noise_std: [0, 0, 0], rate: 0, delay: 0}
        body_rate: {noise_std: [0, 0, 0], rate: 0, delay: 0}
  # (2) Our paper scenario: 250 Hz zero-order hold, jMAVSim sensor noise, GPS 50 Hz / 40 ms.
  - name: paper
    file: scenario.yaml
  # (3) One SITL effect at a time, on top of (2).
  - name: control-50Hz              # mc_dobibs_control ran at ~50 Hz on the position estimate
    file: scenario.yaml
    set: {controller.rate: 50}
  - name: estimator-lowpass-5Hz     # LPE output low-passed at 5 Hz (position and velocity)
    file: scenario.yaml
    set: {sensors.position.lowpass_cutoff: 5, sensors.velocity.lowpass_cutoff: 5}
  - name: gps-delay-0.1s            # a longer effective position/velocity delay than jMAVSim's 40 ms
    file: scenario.yaml
    set: {sensors.position.delay: 0.1, sensors.velocity.delay: 0.1}
  - name: gps-delay-0.29s           # the delay the authors' estimator assumed, as a pure delay
    file: scenario.yaml
    set: {sensors.position.delay: 0.29, sensors.velocity.delay: 0.29}
  - name: thrust-map                # PX4 thrust map: actual thrust = 0.517 u + 7.70 N
    file: scenario.yaml
    set: {actuator.thrust_scale: 0.517, actuator.thrust_bias: 7.70}
  - name: quadratic-drag            # jMAVSim's drag: 0.01 |w - v| (w - v)
    file: scenario.yaml
    set: {disturbance.model: quadratic_drag, disturbance.quadratic_coefficient: 0.01}
  - name: jmavsim-wind              # jMAVSim's wind recurrence (std ~0.38/0.51 m/s at 250 Hz)
    file: scenario.yaml
    set: {wind.model: jmavsim}
  - name: yaw-regulated             # the authors' separate yaw law (gains 1.5, 2.3, psi_d = 0)
    file: scenario.yaml
    set: {controller.yaw.law: regulate}
  # (4) Everything at once (but the 0.29 s delay, which alone destabilises every variant):
  # the SITL-like scenario.
  - name: sitl-like
    file: scenario.yaml
    set:
      controller.rate: 50
      controller.yaw.law: regulate
      controller.clamps.enabled: true
      sensors.position: {lowpass_cutoff: 5}
      sensors.velocity: {lowpass_cutoff: 5}
      actuator: {thrust_scale: 0.517, thrust_bias: 7.70}
      disturbance: {model: quadratic_drag, quadratic_coefficient: 0.01}
      wind.model: jmavsim
