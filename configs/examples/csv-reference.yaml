# A path from a file: samples of a closed loop at 10 Hz (configs/examples/path.csv, positions
# only), turned into a reference with derivatives to the 4th by the quintic smoothing spline
# (cut-off 1 Hz: the samples' millimetre rounding is not differentiated four times). Flown by
# the AscTec Hummingbird preset (RotorPy's parameters, rotor-speed motors and aerodynamics) with
# DOB-IBS; the paper's wind scaled to the smaller vehicle. docs/references.md.
base: ../paper/scenario.yaml
name: csv-reference
duration: 30
vehicle: ../vehicles/hummingbird.yaml
wind: {model: ou, mean: [0, -3, 0], sigma: [1, 1, 0]}
disturbance: {model: linear_drag, linear_coefficient: 0.01}
trajectory:
  type: csv
  path: path.csv                # relative to this file
  cutoff: 1.0                   # Hz; 0 interpolates the samples
initial: {position: [0.5, 0.5, -1.0]}
metrics: {window_start: 2}
output: {path: out/csv-reference.h5}
