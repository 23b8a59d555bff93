# SITL take-off cascade with MPC_THR_MIN above MPC_THR_MAX
base: ../../configs/sitl/2019.yaml
duration: 1
metrics: {window_start: 0.5}
sitl:
  procedure: {enabled: true, px4: {MPC_THR_MIN: 0.95}}
