# unclosed flow sequence
base: ../../configs/paper/scenario.yaml
vehicle: {mass: 1.6, inertia: [0.03, 0.03, 0.05}
