# empty value where a number is expected
base: ../../configs/paper/scenario.yaml
vehicle:
  gravity:
  mass: 1.6
