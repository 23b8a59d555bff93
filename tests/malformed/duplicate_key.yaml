# the same key twice in a section
base: ../../configs/paper/scenario.yaml
vehicle:
  mass: 1.6
  mass: 2.0
