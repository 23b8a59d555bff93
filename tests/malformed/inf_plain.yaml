# plain inf
base: ../../configs/paper/scenario.yaml
actuator: {max_rotor_thrust: inf}
