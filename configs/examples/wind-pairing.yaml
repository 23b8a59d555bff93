# Two scenarios that differ only in the mean wind, -15 m/s (the paper's) and -20 m/s along y.
# Seeds are paired across scenarios by default, so for each seed index both meet the same wind
# innovations (the same gusts around a different mean) and the same sensor noise: the
# difference between the two is measured with the realisation's variance removed
# (docs/guide.md, "Paired comparisons"; docs/configuration.md, section 4).
name: wind-pairing
controllers: [ibs, dob_ibs]
scenarios:
  - {name: w15, file: ../paper/scenario.yaml, set: {wind.mean: [0, -15, 0]}}
  - {name: w20, file: ../paper/scenario.yaml, set: {wind.mean: [0, -20, 0]}}
seeds: 6
traces: none
output: results/wind-pairing
