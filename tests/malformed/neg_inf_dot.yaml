# YAML -.inf
base: ../../configs/paper/scenario.yaml
limits: {ground_z: -.inf}
