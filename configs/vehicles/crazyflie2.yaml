# Bitcraze Crazyflie 2.x as RotorPy publishes it: spencerfolk/rotorpy,
# rotorpy/vehicles/crazyflie_params.py at commit 9b760b898f0cefe1f82348c462e84834d0662c98
# (RotorPy cites Forster 2015, "System Identification of the Crazyflie 2.0 Nano Quadrocopter",
# and Eschmann et al. 2024 for the motor delay; k_thrust "inferred from 14.5 g thrust at
# 2500 rad/s", k_drag "mostly made up").
# Frames: RotorPy's body axes are FLU; here FRD (x kept, y and z negated). Its rotors r1..r4
# (front-left, front-right, rear-right, rear-left, directions +1, -1, +1, -1) are quad_x's
# 2, 0, 3, 1 with the same spins (RotorPy's -1 rotors yaw the body nose-right: quad_x's "ccw").
# RotorPy places the rotors at 0.70710678118 d; quad_x at d / sqrt 2 (9e-13 relative apart).
# Note: the published inertia has Izz = 2.89e-5 > Ixx + Iyy = 2.86e-5 (1 % outside the
# triangle inequality of a rigid body); kept as published.
mass: 0.03                          # kg
inertia: [1.43e-5, 1.43e-5, 2.89e-5]  # kg m^2 (Ixy = Iyz = Ixz = 0)
gravity: 9.81                       # m/s^2 (RotorPy's g)
layout: quad_x
arm_length: 0.043                   # m (d)
rotor:                              # every rotor of the layout
  thrust_coefficient: 2.3e-8        # k_f = k_eta [N s^2/rad^2]
  torque_coefficient: 7.8e-10       # k_m [N m s^2/rad^2]
  max_speed: 2500                   # rad/s (rotor_speed_max): T_max = 0.14375 N
  min_speed: 0                      # rad/s (rotor_speed_min)
  time_constant: 0.072              # s (tau_m)
motor:
  model: rotor_speed
aero:                               # RotorPy's terms (vehicle.hpp, RotorAeroParams)
  rotor_drag: 1.02506e-6            # k_d [N s/(rad m)]
  induced_inflow: 7.553e-7          # k_z [N s/(rad m)]
  translational_lift: 0.0           # k_h [N s^2/m^2]
  flapping: 0.0                     # k_flap [N s/rad]
  frame_drag: [0.0, 0.0, 0.0]       # c_Dx, c_Dy, c_Dz [N s^2/m^2]
