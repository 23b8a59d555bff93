# SITL hover thrust outside the clamps
base: ../../configs/sitl/2019.yaml
duration: 1
metrics: {window_start: 0.5}
sitl:
  output: {hover_normalised: 0.9}
