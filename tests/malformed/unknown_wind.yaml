# unknown wind model
base: ../../configs/paper/scenario.yaml
wind: {model: kaimal}
