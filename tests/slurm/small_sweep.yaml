# A small Table 1-like sweep for tests/slurm/run_slurm_test.sh: the four controllers on the
# paper's Section 4 scenario, shortened to 4 simulated seconds (RMSE window from 2 s), 3 seeds
# each -> 12 runs, no traces. Scenario paths are relative to this file.
name: slurm_small
controllers: [bs, dob_bs, ibs, dob_ibs]
scenarios:
  - name: paper
    file: ../../configs/paper/scenario.yaml
    set: {duration: 4, metrics.window_start: 2}
seeds: 3
base_seed: 2020
traces: none
output: results/slurm_small
