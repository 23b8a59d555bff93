# gain given as a word
base: ../../configs/paper/scenario.yaml
controller: {gains: {k2: four}}
