# yaw beyond pi
base: ../../configs/paper/scenario.yaml
initial: {euler: [0, 0, 3.2]}
