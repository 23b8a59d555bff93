# The paper's scenario with BS in continuous time: its states integrated with the
# plant by the ODE solver (the loop Theorem 1 is about).
base: scenario.yaml
name: paper-bs-continuous
controller:
  type: bs
  mode: continuous
output:
  path: out/paper-bs-continuous.h5
