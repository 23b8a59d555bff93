# The paper's scenario flown by BS (sampled at 250 Hz).
base: scenario.yaml
name: paper-bs
controller:
  type: bs
output:
  path: out/paper-bs.h5
