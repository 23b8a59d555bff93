# Ablation of the SITL replica (docs/reproduction.md, "The SITL replica"): the 2019 replica of
# configs/sitl/2019.yaml, then one replica element removed at a time, then the code-as-flown
# options one at a time, then the 2020 replica. 10 paired seeds per cell; gains 4 / 0.5
# throughout, no per-controller tuning.
name: sitl-ablation
controllers: [bs, dob_bs, ibs, dob_ibs]
seeds: 10
base_seed: 2020
output: results/sitl-ablation
paper_rmse: {BS: 0.26645, DOB-BS: 0.14387, IBS: 0.088845, DOB-IBS: 0.052095}
scenarios:
  - name: replica-2019             # every element on (configs/sitl/2019.yaml)
    file: 2019.yaml
  # One pipeline element removed at a time.
  - name: estimator-truth          # LPE and attitude_estimator_q -> the true state at each LPE loop
    file: 2019.yaml
    set: {sitl.estimator: truth}
  - name: delays-matched           # LPE's assumed GPS delay = the mean age of its GPS fixes (0.44 s)
    file: 2019.yaml
    set: {sitl.delays: matched}
  - name: rates-250Hz              # LPE, controller and outputs on every 4 ms step
    file: 2019.yaml
    set: {sitl.rates: 250hz}
  - name: mixer-ideal              # PX4 4w mixer -> exact allocation of the same per-unit torques
    file: 2019.yaml
    set: {sitl.mixer: ideal}
  - name: output-path-ideal        # the law's physical (u, tau) reach the allocation unclamped
    file: 2019.yaml
    set: {sitl.output_path: ideal}
  - name: figure8-correct          # the integrated phase (pi, exact derivatives) instead of the authors'
    file: 2019.yaml
    set: {trajectory.phase: integrated}
  - name: latency-off              # no jMAVSim one-step latency
    file: 2019.yaml
    set: {sitl.one_step_latency: false}
  - name: sim-step-jitter          # jMAVSim's fixed-rate 4 ms step with wake-up latency: period std 1 ms
    file: 2019.yaml                # (a loaded desktop; an idle one ~0.1 ms; sitl/timing.hpp FixedRateClock)
    set: {sitl.sim_step_jitter: 0.001}
  # The authors' code as flown, one option at a time (off = the paper's handling).
  - name: code-paper-law           # every code-as-flown option off: the paper's law in the pipeline
    file: 2019.yaml
    set: {sitl.code.enabled: false}
  - name: code-no-reset            # integrators kept (no per-loop reset); everything else 2019
    file: 2019.yaml
    set: {sitl.code.integrator_reset: none}
  - name: code-no-dhat-limits      # no d^ clamp, no z conditional stop
    file: 2019.yaml
    set: {sitl.code.dhat_clamp: null, sitl.code.z_stop: null}
  - name: code-no-extras           # no 2019 extra torque terms
    file: 2019.yaml
    set: {sitl.code.torque_extras: false}
  - name: replica-2020             # the 2020 history (configs/sitl/2020.yaml)
    file: 2020.yaml
