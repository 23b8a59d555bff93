# unknown actuator model
base: ../../configs/paper/scenario.yaml
actuator: {model: servo}
