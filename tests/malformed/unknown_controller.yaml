# unknown controller type
base: ../../configs/paper/scenario.yaml
controller: {type: pid}
