# The ANCLQ2 quadrotor of the paper (Section 4; Fink 2018), as configured in jMAVSim:
# "x" frame, 16.5 cm arms, 1.6 kg, J = diag(0.03, 0.03, 0.05) kg m^2.
mass: 1.6                     # kg
inertia: [0.03, 0.03, 0.05]   # kg m^2, principal axes
gravity: 9.81                 # m/s^2
arm_length: 0.165             # m
