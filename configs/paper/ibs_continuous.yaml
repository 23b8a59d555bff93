# The paper's scenario with IBS in continuous time: its states integrated by CVODE with the
# plant (the loop Theorem 1 is about).
base: scenario.yaml
name: paper-ibs-continuous
controller:
  type: ibs
  mode: continuous
output:
  path: out/paper-ibs-continuous.h5
