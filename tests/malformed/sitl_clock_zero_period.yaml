# SITL output clock that can draw a zero period (quantum above the mean, no min_period)
base: ../../configs/sitl/2019.yaml
duration: 1
metrics: {window_start: 0.5}
sitl:
  output_clock: {mean: 0.0005, spread: 0, quantum: 0.001, min_period: 0}
