# negative mass
base: ../../configs/paper/scenario.yaml
vehicle:
  mass: -1.6
