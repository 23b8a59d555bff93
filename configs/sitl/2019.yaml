# The SITL replica, 2019 history (ANCL/UAV_DOBIBS ed6a6b6; controller code of Nov 2019): the
# paper's Section 4 scenario flown through the pipeline Table 1 was most likely measured in
# (docs/sitl-code-as-flown.md §3.3). Sources: CAF = docs/sitl-code-as-flown.md, IF =
# docs/implementation-facts.md. Everything not set here is the paper scenario's.
name: sitl-2019
base: ../paper/scenario.yaml
vehicle:
  gravity: 9.80665            # jMAVSim's g (CAF §0; IF "The vehicle")
actuator:
  reaction_from_command: true # jMAVSim: reaction torque from the command before the lag (IF)
disturbance:
  model: quadratic_drag       # jMAVSim drag 0.01 |w - v| (w - v) (IF)
  quadratic_coefficient: 0.01
wind:
  model: jmavsim              # jMAVSim's recurrence, one shared draw, dt-scaled (IF)
  mean: [0, -15, 0]           # the paper's W (Section 4, after eq. (14): "W = [0, -15, 0]^T m/s",
                              # set in jMAVSim's GUI); the 2019 source itself sets none (CAF §1.9)
  sigma: [6, 8, 0]            # 2019 jMAVSim wind deviation (CAF §1.9)
  time_constant: 2            # s (IF)
controller:
  model: {gravity: 9.81}      # g = 9.81 inside the law (CAF §0)
  initial_thrust: 15.7        # u at switch-on [N] (paper; CAF §2.5)
trajectory:
  type: figure8
  center: [0, 0, -0.85]       # the authors' figure-8 is centred at x = 0 (CAF §0)
  phase: authors              # pi = 3.14, theta = 2 pi t / T(t), T frozen in the feed-forward (CAF §0)
  authors_pi: 3.14
initial:
  position: [0, 0, -1]        # 2019 hover point of mc_pos_control (CAF §1.9)
sitl:
  preset: "2019"              # every pipeline and code-as-flown value of that history (src/sitl/replica.cpp)
