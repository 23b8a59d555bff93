# start below the ground (NED: z > 0)
base: ../../configs/paper/scenario.yaml
initial: {position: [0.5, 0.5, 0.5]}
