# a constant force with the drag model
base: ../../configs/paper/scenario.yaml
disturbance: {model: linear_drag, force: [1, 0, 0]}
