# string where a number is expected
base: ../../configs/paper/scenario.yaml
vehicle:
  mass: heavy
