# unknown controller mode
base: ../../configs/paper/scenario.yaml
controller: {mode: hybrid}
