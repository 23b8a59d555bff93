# The SITL replica, 2020 history (ANCL/UAV_DOBIBS master 65f39f5, Aug 2020): the released code
# and master's jMAVSim. Sources: CAF = docs/sitl-code-as-flown.md, IF =
# docs/implementation-facts.md. Gains stay the paper's (k = 4, k_df = 0.5): the released
# defaults are 2 / 2, frozen at module start (CAF §2.1) — with constant parameters in a
# simulation the freeze has no further effect, and no per-controller tuning is ever done.
name: sitl-2020
base: ../paper/scenario.yaml
vehicle:
  gravity: 9.80665            # jMAVSim's g (CAF §0)
actuator:
  reaction_from_command: true # jMAVSim: reaction torque from the command before the lag (IF)
disturbance:
  model: quadratic_drag       # jMAVSim drag 0.01 |w - v| (w - v) (IF)
  quadratic_coefficient: 0.01
wind:
  model: none                 # master's jMAVSim has no wind (CAF §2.5, §3.2)
controller:
  model: {gravity: 9.81}      # g = 9.81 inside the law (CAF §0)
  initial_thrust: 15.7        # u := 15.7 N by the reset before switch-on (CAF §2.2, §2.5)
trajectory:
  type: figure8
  center: [0, 0, -0.85]       # the authors' figure-8 is centred at x = 0 (CAF §0)
  phase: authors              # pi = 3.14, theta = 2 pi t / T(t), T frozen in the feed-forward (CAF §0)
  authors_pi: 3.14
initial:
  position: [0.5, 0.5, -1]    # master's hover point (CAF §2.5): p~(0) = (0.5, 0.5, -0.15) as printed
sitl:
  preset: "2020"              # master's jMAVSim sensors (GPS 20 ms / 30 ms), J = (0.01, 0.01, 0.05),
                              # (u - 15.7)/60 + 0.51, clamps 2 / 30 / 12, mixed u (src/sitl/replica.cpp)
