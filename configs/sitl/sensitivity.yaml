# Sensitivity of the 2019 replica's Table 1 to what the paper does not state (docs/reproduction.md,
# "Why our numbers differ from the paper's"): the mean wind |W| (the paper states 15 m/s, the 2019
# source sets none), the error the RMSE is of (truth or the law's estimate), LPE's assumed GPS
# delay (the authors' 0.29 s or matched to the 0.44 s the fixes really have), and the take-off
# and hover before switch-on (none, 5 s, 10 s). 10 paired seeds per cell.
name: sitl-sensitivity
controllers: [bs, dob_bs, ibs, dob_ibs]
scenarios:
  - name: switch-on-at-hover
    file: 2019.yaml
  - name: switch-on-at-hover-matched-delay
    file: 2019.yaml
    set: {sitl.delays: matched}
  - name: takeoff-hover5
    file: 2019.yaml
    set: {sitl.procedure.enabled: true, sitl.procedure.hover_duration: 5}
  - name: takeoff-hover5-matched-delay
    file: 2019.yaml
    set: {sitl.procedure.enabled: true, sitl.procedure.hover_duration: 5, sitl.delays: matched}
  - name: takeoff-hover10
    file: 2019.yaml
    set: {sitl.procedure.enabled: true, sitl.procedure.hover_duration: 10}
  - name: takeoff-hover10-matched-delay
    file: 2019.yaml
    set: {sitl.procedure.enabled: true, sitl.procedure.hover_duration: 10, sitl.delays: matched}
grid:
  wind.mean: [[0, 0, 0], [0, -5, 0], [0, -10, 0], [0, -15, 0]]
  metrics.error: [truth, estimate]
seeds: 10
base_seed: 2020
traces: none
output: results/sitl-sensitivity
paper_rmse: {BS: 0.26645, DOB-BS: 0.14387, IBS: 0.088845, DOB-IBS: 0.052095}
