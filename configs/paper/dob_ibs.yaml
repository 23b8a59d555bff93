# The paper's scenario flown by DOB-IBS (sampled at 250 Hz).
base: scenario.yaml
name: paper-dob_ibs
controller:
  type: dob_ibs
output:
  path: out/paper-dob_ibs.h5
