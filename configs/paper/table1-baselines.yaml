# Table 1 with the baselines researchers compare against (not in the paper): the paper's four
# controllers, unchanged (same scenario, gains 4 and 0.5, no re-tuning), plus geometric SE(3)
# tracking (Lee et al. 2010) with its documented default gains and the PX4-style cascade with
# PX4's current defaults, both on the scenario's 250 Hz control loop (docs/baselines.md). Same
# scenario, same 20 paired seeds as table1.yaml: every controller meets the same wind and noise
# for a given seed index. Rendered by scripts/table1.py (baseline rows marked "not in the paper").
name: table1-baselines
controllers: [bs, dob_bs, ibs, dob_ibs, se3, px4]
scenarios:
  - name: paper
    file: scenario.yaml
seeds: 20
base_seed: 2020
traces: {first: 1}
# SE(3) flies through a thrust-priority allocation (collective and roll/pitch first, yaw gives way,
# as an autopilot's mixer does) instead of the per-rotor clipping the paper's model has; the
# paper's four and the PX4 cascade (whose own mixer keeps every rotor in range) keep the clipping.
per_controller:
  se3: {actuator.allocation: thrust_priority}
paired: {reference: dob_ibs}   # paired differences against the paper's DOB-IBS, not the last listed
output: results/table1-baselines
paper_rmse:              # Table 1, steady-state RMSE of ||p~|| [m]; the baselines have none
  BS: 0.26645
  DOB-BS: 0.14387
  IBS: 0.088845
  DOB-IBS: 0.052095
