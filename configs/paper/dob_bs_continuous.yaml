# The paper's scenario with DOB_BS in continuous time: its states integrated with the
# plant by the ODE solver (the loop Theorem 1 is about).
base: scenario.yaml
name: paper-dob_bs-continuous
controller:
  type: dob_bs
  mode: continuous
output:
  path: out/paper-dob_bs-continuous.h5
