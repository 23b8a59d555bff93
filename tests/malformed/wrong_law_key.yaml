# backstepping gains with a baseline law: only the chosen law's keys are read
controller:
  type: se3
  gains: {k1: 3}
