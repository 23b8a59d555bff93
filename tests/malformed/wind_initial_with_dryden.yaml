# an initial wind is a key of ou and jmavsim only
base: ../../configs/paper/scenario.yaml
wind: {model: dryden, initial: [0, -15, 0]}
