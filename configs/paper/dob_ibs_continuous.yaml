# The paper's scenario with DOB-IBS in continuous time: its states integrated with the
# plant by the ODE solver (the loop Theorem 1 is about).
base: scenario.yaml
name: paper-dob_ibs-continuous
controller:
  type: dob_ibs
  mode: continuous
output:
  path: out/paper-dob_ibs-continuous.h5
