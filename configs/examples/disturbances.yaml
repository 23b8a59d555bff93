# Disturbance study (docs/disturbances.md): the paper's controllers on the Section 4 scenario
# (figure-8, rotor lag and saturation, 250 Hz sampled control, jMAVSim-like sensors, linear drag
# c (w - v) with c = 0.03), one disturbance per scenario, 20 seeds. Seeds are paired: every
# controller, in every scenario, meets the same seed for a given seed index (each scenario draws its
# own wind model from it), so differences between controllers are paired differences.
# The paper's four laws (gains 4 / 0.5, no re-tuning) and the two baselines researchers compare
# against (not in the paper; docs/baselines.md): geometric SE(3) and the PX4-style cascade.
name: disturbances
controllers: [bs, dob_bs, ibs, dob_ibs, se3, px4]
seeds: 20
base_seed: 2020
paired: {reference: dob_ibs}   # paired differences against DOB-IBS
# SE(3) flies through the thrust-priority allocation, as in configs/paper/table1-baselines.yaml
# (with per-rotor clipping it loses 10 of 20 seeds at the start: docs/baselines.md).
per_controller:
  se3: {actuator.allocation: thrust_priority}
output: results/disturbances
scenarios:
  # The paper's Ornstein-Uhlenbeck wind: W = (0, -15, 0) m/s, sigma = (6, 8, 0) m/s, tau = 2 s.
  - name: ou
    file: ../paper/scenario.yaml
  # MIL-F-8785C low-altitude Dryden turbulence on the same mean wind (h floored at 10 ft,
  # V = |W| = 15 m/s): sigma_u = sigma_v = 1.51 / 3.03 / 4.54 m/s, sigma_w = 0.77 / 1.54 /
  # 2.31 m/s, L_u = L_v = 23.1 m, L_w = 3.05 m.
  - name: dryden-light
    file: ../paper/scenario.yaml
    set: {wind.model: dryden, wind.turbulence.severity: light}
  - name: dryden-moderate
    file: ../paper/scenario.yaml
    set: {wind.model: dryden, wind.turbulence.severity: moderate}
  - name: dryden-severe
    file: ../paper/scenario.yaml
    set: {wind.model: dryden, wind.turbulence.severity: severe}
  - name: von-karman-severe
    file: ../paper/scenario.yaml
    set: {wind.model: von_karman, wind.turbulence.severity: severe}
  # Repeated lateral 1-cosine gusts of 10 m/s (on the 15 m/s mean) lasting 2 s, every 6 s from
  # t = 21 s, inside the RMSE window [20, 60] s.
  - name: gusts-1cos
    file: ../paper/scenario.yaml
    set:
      wind.model: gust
      wind.gust: {shape: one_minus_cosine, amplitude: [0, -10, 0], onset: 21, duration: 2, period: 6}
  # The paper's OU wind plus rotor drag (H-force k_h T (I - b3 b3^T)(w - v)): k_h = 0.005 s/m
  # (1.2 N at hover thrust in the 15 m/s mean wind) and 0.02 s/m (4.7 N; the order of
  # Faessler et al. 2018's identified d / g).
  - name: ou-rotor-drag-0.005
    file: ../paper/scenario.yaml
    set: {disturbance.aero.rotor_drag: 0.005}
  - name: ou-rotor-drag
    file: ../paper/scenario.yaml
    set: {disturbance.aero.rotor_drag: 0.02}
