# The paper's scenario with IBS in continuous time: its states integrated with the
# plant by the ODE solver (the loop Theorem 1 is about).
base: scenario.yaml
name: paper-ibs-continuous
controller:
  type: ibs
  mode: continuous
output:
  path: out/paper-ibs-continuous.h5
