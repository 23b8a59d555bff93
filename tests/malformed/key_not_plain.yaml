# a list used as a mapping key
base: ../../configs/paper/scenario.yaml
? [a, b]
: 1
