# Set-point hold at [0, 0, -1] m from the paper's start, in a 5 m/s constant wind.
base: ../paper/scenario.yaml
name: hover-constant-wind
duration: 20
wind: {model: constant, mean: [0, -5, 0]}
trajectory: {type: hover, position: [0, 0, -1]}
metrics: {window_start: 10}
output: {path: out/hover.h5}
