# number with a unit suffix
base: ../../configs/paper/scenario.yaml
duration: 60s
