# Geometric SE(3) tracking with RotorPy's SE3Control defaults (rotorpy/controllers/
# quadrotor_control.py) scaled to this vehicle: position/velocity gains times the mass 1.6 kg,
# attitude gains times the inertia diag(0.03, 0.03, 0.05) kg m^2 (docs/baselines.md).
#   dobibs-sim run configs/baselines/se3_rotorpy.yaml
base: ../paper/scenario.yaml
name: paper-se3-rotorpy
controller:
  type: se3
  se3:
    k_x: [10.4, 10.4, 24]          # N/m      (6.5, 6.5, 15) x m
    k_v: [6.4, 6.4, 14.4]          # N s/m    (4, 4, 9) x m
    k_R: [16.32, 16.32, 27.2]      # N m      544 x J
    k_Omega: [1.399, 1.399, 2.332] # N m s    46.64 x J
    psi_d: 0
