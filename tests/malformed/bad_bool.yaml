# boolean with a bad value
base: ../../configs/paper/scenario.yaml
controller: {clamps: {enabled: maybe}}
