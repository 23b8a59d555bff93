# 3DR Iris as PX4's Gazebo-classic SITL models it: PX4/PX4-SITL_gazebo-classic,
# models/iris/iris.sdf.jinja (links, joints, gazebo_motor_model plugins) and models/gps/gps.sdf,
# at commit 807b67bb3007113ea52fd36ec2cefae4a5fa3f85.
# Mass and inertia: the composite rigid body of the model's links about their common centre of
# mass (parallel-axis theorem): base_link 1.5 kg, J = diag(0.029125, 0.029125, 0.055225) at the
# origin; /imu_link 0.015 kg at (0, 0, 0.02); rotor_0..3 0.005 kg each at (+-0.13, -+0.22 / +-0.2,
# 0.023) with diag(9.75e-7, 2.73104e-4, 2.74004e-4); gps0 0.015 kg at (0.05, 0, 0.04), 1e-5 each
# (SDF frame FLU). Total 1.55 kg, centre of mass at (0.48387, 0, 0.87742) mm; converted to FRD.
# Rotors: positions relative to that centre of mass, FRD. The SDF's order is quad_x's
# (0 front-right ccw, 1 rear-left ccw, 2 front-left cw, 3 rear-right cw; Gazebo's ccw rotor
# yaws the body nose-right like PX4's). Arms are unequal (0.22 front, 0.20 rear laterally), so
# the hover allocation is not T/4 per rotor.
# Motor (gazebo_motor_model): thrust motorConstant w^2 = 5.84e-6 w^2, drag torque
# momentConstant * thrust = 0.06 * thrust, maxRotVelocity 1100 rad/s (T_max = 7.0664 N),
# first-order rotor-speed filter with timeConstantUp 0.0125 s, timeConstantDown 0.025 s.
# rotorDragCoefficient 1.75e-4: Gazebo's air drag -|w| k u_perp at each rotor is this model's
# rotor_drag term. Not modelled: rollingMomentCoefficient 1e-6 (-|w| s mu u_perp, a moment), the
# thrust reduction with axial airspeed (1 - |u_par| / 25 m/s), the rotors' gyroscopic effect.
mass: 1.55                          # kg
inertia:                            # kg m^2, FRD, about the centre of mass
  - [3.007228670968e-2, 0.0, 2.934193548387e-5]
  - [0.0, 3.065193980645e-2, 0.0]
  - [2.934193548387e-5, 0.0, 5.760015309677e-2]
gravity: 9.81
rotor:                              # defaults for every entry of `rotors`
  thrust_coefficient: 5.84e-6       # motorConstant [N s^2/rad^2]
  torque_coefficient: 3.504e-7      # momentConstant x motorConstant [N m s^2/rad^2]
  max_speed: 1100                   # rad/s (maxRotVelocity)
  min_speed: 0
  time_constant: 0.0125             # s (timeConstantUp)
  time_constant_down: 0.025         # s (timeConstantDown)
rotors:
  - {position: [0.129516129032, 0.22, -0.0221225806452], spin: ccw}   # rotor_0
  - {position: [-0.130483870968, -0.2, -0.0221225806452], spin: ccw}  # rotor_1
  - {position: [0.129516129032, -0.22, -0.0221225806452], spin: cw}   # rotor_2
  - {position: [-0.130483870968, 0.2, -0.0221225806452], spin: cw}    # rotor_3
motor:
  model: rotor_speed
aero:
  rotor_drag: 1.75e-4               # rotorDragCoefficient [N s/(rad m)]
  induced_inflow: 0.0
  translational_lift: 0.0
  flapping: 0.0
  frame_drag: [0.0, 0.0, 0.0]
