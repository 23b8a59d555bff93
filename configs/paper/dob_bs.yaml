# The paper's scenario flown by DOB-BS (sampled at 250 Hz).
base: scenario.yaml
name: paper-dob_bs
controller:
  type: dob_bs
output:
  path: out/paper-dob_bs.h5
