# number where a section is expected
base: ../../configs/paper/scenario.yaml
controller:
  gains: 4
