# YAML .inf
base: ../../configs/paper/scenario.yaml
duration: .inf
