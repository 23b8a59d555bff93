# Table 1 of the paper, reproduced over seeds: the four controllers on the Section 4 scenario
# (ramped figure-8, start at [0.5, 0.5, -1] in hover, OU wind, rotor lag and saturation, 250 Hz
# sampled control, gains 4 and 0.5), 20 wind/noise realisations each. Seeds are paired: all
# four controllers meet the same wind and noise for a given seed index.
name: table1
controllers: [bs, dob_bs, ibs, dob_ibs]
scenarios:
  - name: paper
    file: scenario.yaml
seeds: 20
base_seed: 2020
traces: {first: 1}       # keep the HDF5 trace of seed 0 of each controller (for the figures)
output: results/table1
paper_rmse:              # Table 1, steady-state RMSE of ||p~|| [m] (one SITL flight each)
  BS: 0.26645
  DOB-BS: 0.14387
  IBS: 0.088845
  DOB-IBS: 0.052095
