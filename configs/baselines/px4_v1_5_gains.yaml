# The PX4-style cascade with the v1.5-era velocity gains the authors' firmware carried
# (mc_pos_control_main.cpp @ 4ea72f35ed, 2016-11; docs/baselines.md). Not v1.5's cascade: it
# feeds the reference velocity forward, has no 1/cos(tilt) z compensation, no velocity
# set-point slew or whole-vector speed limit, and keeps today's MPC_XY_VEL_MAX, MPC_Z_VEL_MAX_DN,
# rate I and yaw-rate limit (docs/baselines.md, "Parameters"). The velocity PID
# outputs the normalised thrust vector directly (no acceleration stage, no acceleration
# feed-forward), tilt limit |thr_xy| <= -thr_z tan(tilt), z priority at MPC_THR_MAX, integration
# stopped on saturated axes; MC_ROLL_P/MC_PITCH_P 6.5 (the value before 2025-06). Every other
# parameter keeps its current default. The loops at PX4's rates 400/200/100 Hz.
#   dobibs-sim run configs/baselines/px4_v1_5_gains.yaml
base: ../paper/scenario.yaml
name: paper-px4-v1.5-gains
controller:
  type: px4
  mode: sampled
  rate: 400                   # body-rate loop [Hz]
  loop_rates: {position: 100, attitude: 200}
  px4:
    velocity_output: thrust
    MPC_XY_P: 0.95
    MPC_Z_P: 1.0
    MPC_XY_VEL_P_ACC: 0.09    # v1.5: MPC_XY_VEL_P (normalised thrust per m/s)
    MPC_XY_VEL_I_ACC: 0.02    # v1.5: MPC_XY_VEL_I
    MPC_XY_VEL_D_ACC: 0.01    # v1.5: MPC_XY_VEL_D
    MPC_Z_VEL_P_ACC: 0.2      # v1.5: MPC_Z_VEL_P
    MPC_Z_VEL_I_ACC: 0.02     # v1.5: MPC_Z_VEL_I
    MPC_Z_VEL_D_ACC: 0.0      # v1.5: MPC_Z_VEL_D
    MPC_THR_MAX: 0.9
    MC_ROLL_P: 6.5
    MC_PITCH_P: 6.5
