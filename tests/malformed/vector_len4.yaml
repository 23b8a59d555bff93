# vector of 4 elements
base: ../../configs/paper/scenario.yaml
initial:
  position: [0.5, 0.5, -1, 0]
