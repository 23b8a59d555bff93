# initial thrust below the minimum thrust
base: ../../configs/paper/scenario.yaml
controller: {initial_thrust: 0.0005}
