# seed given as a word
base: ../../configs/paper/scenario.yaml
seed: lucky
