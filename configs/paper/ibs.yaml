# The paper's scenario flown by IBS (sampled at 250 Hz).
base: scenario.yaml
name: paper-ibs
controller:
  type: ibs
output:
  path: out/paper-ibs.h5
