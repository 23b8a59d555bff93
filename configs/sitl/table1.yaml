# Table 1 in the SITL replica the paper most likely used: the 2019 history (k = 4 / k_df = 0.5
# are its defaults, its jMAVSim has the paper's wind deviation (6, 8, 0), and only its code
# produces a d^_f3 of the size of Fig. 6; docs/sitl-code-as-flown.md §3.3), under the paper's
# stated mean wind W = (0, -15, 0) m/s (configs/sitl/2019.yaml). Four controllers x 20 paired
# seeds, in both metrics: the truth p - p_d, and the estimate p^ - p_d the law was fed (what
# the authors' module logged; which one Table 1 used is not in the paper). The two scenarios
# fly the same runs (same seeds, same bits) and differ only in the error the RMSE is of.
# Every flight starts as the authors' did: PX4's cascade takes off and hovers 8 s in the
# authors' hover mode, then the pilot switches the law on (sitl.procedure; the authors' README
# order: start, hover mode, arm, active mode). Under the paper's wind no seed is lost and the
# means are within 1.5 % of a start at switch-on (docs/reproduction.md, "The take-off and
# hover before switch-on"). Measured in docs/reproduction.md, "Why our numbers differ from the
# paper's".
name: sitl-table1
controllers: [bs, dob_bs, ibs, dob_ibs]
scenarios:
  - name: sitl-2019-truth
    file: 2019.yaml
    set: {sitl.procedure.enabled: true, sitl.procedure.hover_duration: 8}
  - name: sitl-2019-estimate
    file: 2019.yaml
    set: {sitl.procedure.enabled: true, sitl.procedure.hover_duration: 8, metrics.error: estimate}
seeds: 20
base_seed: 2020
traces: {first: 1}
output: results/sitl-table1
paper_rmse:              # Table 1, steady-state RMSE of ||p~|| [m] (one SITL flight each)
  BS: 0.26645
  DOB-BS: 0.14387
  IBS: 0.088845
  DOB-IBS: 0.052095
