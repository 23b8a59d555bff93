# seed not an integer
base: ../../configs/paper/scenario.yaml
seed: 1.5
