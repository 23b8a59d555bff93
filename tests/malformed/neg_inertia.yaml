# negative inertia entry (block list)
base: ../../configs/paper/scenario.yaml
vehicle:
  inertia:
    - 0.03
    - 0.03
    - -0.05
