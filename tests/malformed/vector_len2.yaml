# vector of 2 elements
base: ../../configs/paper/scenario.yaml
vehicle: {inertia: [0.03, 0.03]}
