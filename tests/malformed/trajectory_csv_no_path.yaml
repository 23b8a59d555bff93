# trajectory.type csv without a file
base: ../../configs/paper/scenario.yaml
trajectory: {type: csv}
