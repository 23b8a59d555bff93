# AscTec Hummingbird as RotorPy publishes it: spencerfolk/rotorpy,
# rotorpy/vehicles/hummingbird_params.py at commit 9b760b898f0cefe1f82348c462e84834d0662c98
# (RotorPy's sources: digitalrepository.unm.edu ece_etds 1189, IEEE 7991501; "the k_d and k_z
# terms are an order of magnitude smaller because 10^-3 was too large").
# Frames and rotor order as in crazyflie2.yaml (FLU -> FRD; RotorPy's r1..r4 are quad_x's
# 2, 0, 3, 1, same spins). Open-loop agreement with RotorPy's model: docs/vehicles.md.
mass: 0.5                           # kg
inertia: [3.65e-3, 3.68e-3, 7.03e-3]  # kg m^2 (products 0)
gravity: 9.81
layout: quad_x
arm_length: 0.17                    # m (d)
rotor:
  thrust_coefficient: 5.57e-6       # k_f = k_eta [N s^2/rad^2]
  torque_coefficient: 1.36e-7       # k_m [N m s^2/rad^2]
  max_speed: 1500                   # rad/s: T_max = 12.5325 N per rotor
  min_speed: 0
  time_constant: 0.005              # s (tau_m)
motor:
  model: rotor_speed
aero:
  rotor_drag: 1.19e-4               # k_d
  induced_inflow: 2.32e-4           # k_z
  translational_lift: 3.39e-3       # k_h
  flapping: 0.0                     # k_flap
  frame_drag: [0.5e-2, 0.5e-2, 1e-2]  # c_Dx, c_Dy, c_Dz
