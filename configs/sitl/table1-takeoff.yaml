# Table 1 in the 2019 replica (configs/sitl/table1.yaml) with the authors' procedure before
# switch-on (docs/sitl-code-as-flown.md §1.9; docs/reproduction.md, "The SITL replica"): the
# vehicle starts 0.1 m above the ground below the hover point, PX4's v1.5-era cascade takes off
# and holds (0, 0, -1) through LPE and attitude_estimator_q for 8 s, and the 2019 module runs in
# hover mode all along (p_d = (0, 0, -0.85); delta1, u, I_z integrate unclamped from u = 10 N;
# z frozen), so its first active loop carries the hover-phase accumulations once. t = 0 is the
# switch-on command; the metrics window [20, 60] s is unchanged. Hover 8 s: take-off and the
# cascade's settling take about 4 s (tests: test_sitl_procedure), and the authors' README order
# (start, hover mode, arm, active mode) puts a few seconds of hover after it; the runs below
# also use 5 s and 10 s to show how the hover length matters.
name: sitl-table1-takeoff
controllers: [bs, dob_bs, ibs, dob_ibs]
seeds: 20
base_seed: 2020
traces: {first: 1}
output: results/sitl-table1-takeoff
paper_rmse: {BS: 0.26645, DOB-BS: 0.14387, IBS: 0.088845, DOB-IBS: 0.052095}
scenarios:
  - name: takeoff-2019-hover8      # the procedure as flown (2019 history)
    file: 2019.yaml
    set: {sitl.procedure.enabled: true, sitl.procedure.hover_duration: 8}
  - name: takeoff-2019-hover5      # shorter hover: smaller hover-phase accumulations
    file: 2019.yaml
    set: {sitl.procedure.enabled: true, sitl.procedure.hover_duration: 5}
  - name: takeoff-2019-hover10     # longer hover
    file: 2019.yaml
    set: {sitl.procedure.enabled: true, sitl.procedure.hover_duration: 10}
  - name: takeoff-2019-hover8-no-accumulation  # same take-off/hover, law started at switch-on (delta1 = 0, z = 0, u = 15.7)
    file: 2019.yaml
    set: {sitl.procedure.enabled: true, sitl.procedure.hover_duration: 8, sitl.procedure.hover_integrates: false}
  # The observer run in hover mode as well (2020's handling, docs/sitl-code-as-flown.md §2.2) instead of 2019's obs = 0
  # before switch-on (sitl.code.observer_gate: active_only in the 2019 preset).
  - name: takeoff-2019-hover8-observer-always
    file: 2019.yaml
    set: {sitl.procedure.enabled: true, sitl.procedure.hover_duration: 8, sitl.code.observer_gate: always}
  # A second active episode without a reboot: 2019 never resets z, so it starts where the first
  # episode's z stopped (the z stop at 6 N on the vertical axis, docs/reproduction.md "Fig. 6").
  - name: takeoff-2019-hover8-z-carried-over
    file: 2019.yaml
    set: {sitl.procedure.enabled: true, sitl.procedure.hover_duration: 8, sitl.code.z_carry_over: [0, 0, -6]}
