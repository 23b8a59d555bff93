# a 3 x 3 inertia with a short row
base: ../../configs/paper/scenario.yaml
vehicle:
  inertia: [[0.03, 0, 0], [0, 0.03], [0, 0, 0.05]]
