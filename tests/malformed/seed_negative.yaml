# negative seed
base: ../../configs/paper/scenario.yaml
seed: -1
