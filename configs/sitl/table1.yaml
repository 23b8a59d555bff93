# Table 1 in the SITL replica the paper most likely used: the 2019 history (k = 4 / k_df = 0.5
# are its defaults, its jMAVSim has the paper's wind deviation (6, 8, 0), and only its code
# produces a d^_f3 of the size of Fig. 6; docs/sitl-code-as-flown.md §3.3; measured in
# docs/reproduction.md, "The SITL replica"). Four controllers x 20 paired seeds.
name: sitl-table1
controllers: [bs, dob_bs, ibs, dob_ibs]
scenarios:
  - name: sitl-2019
    file: 2019.yaml
seeds: 20
base_seed: 2020
traces: {first: 1}
output: results/sitl-table1
paper_rmse:              # Table 1, steady-state RMSE of ||p~|| [m] (one SITL flight each)
  BS: 0.26645
  DOB-BS: 0.14387
  IBS: 0.088845
  DOB-IBS: 0.052095
