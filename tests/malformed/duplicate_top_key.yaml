# the same key twice at the top level
base: ../../configs/paper/scenario.yaml
duration: 30
duration: 40
