# a word inside a vector
base: ../../configs/paper/scenario.yaml
wind: {sigma: [6, eight, 0]}
