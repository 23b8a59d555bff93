# zero inertia entry
base: ../../configs/paper/scenario.yaml
vehicle: {inertia: [0.03, 0, 0.05]}
