# SITL output clamps in the wrong order (std::clamp with lo > hi)
base: ../../configs/sitl/2019.yaml
duration: 1
metrics: {window_start: 0.5}
sitl:
  output: {thrust_min: 0.8, thrust_max: 0.7}
