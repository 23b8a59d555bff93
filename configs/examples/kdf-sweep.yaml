# A sweep over one gain: the observer gain k_df of the two observer variants, on the paper's
# Section 4 scenario, five seeds per point (paired: every grid point and controller meets the
# same wind and noise for a given seed index). Plot it with
#   scripts/grid_plot.py results/kdf-sweep --key controller.gains.k_df --log-x
# (docs/guide.md). The paper's value is k_df = 0.5.
name: kdf-sweep
controllers: [dob_bs, dob_ibs]
scenarios:
  - {name: paper, file: ../paper/scenario.yaml}
seeds: 5
grid:
  controller.gains.k_df: [0.1, 0.3, 1, 3, 10]
traces: none
output: results/kdf-sweep
