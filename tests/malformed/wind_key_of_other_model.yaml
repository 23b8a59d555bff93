# a key of the OU process with a constant wind (accepted and ignored before the choice rule)
base: ../../configs/paper/scenario.yaml
wind:
  model: constant
  sigma: [1, 1, 0]
