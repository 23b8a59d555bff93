# YAML .nan
base: ../../configs/paper/scenario.yaml
vehicle: {mass: .nan}
