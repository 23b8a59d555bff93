# SITL output clock that never ticks within the run
base: ../../configs/sitl/2019.yaml
duration: 1
metrics: {window_start: 0.5}
sitl:
  output_clock: {mean: 5}
