# the second of two bases does not exist
base: [../../configs/paper/scenario.yaml, nowhere/extra.yaml]
