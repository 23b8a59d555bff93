# the output path is an existing directory
base: ../../configs/paper/scenario.yaml
duration: 2
metrics: {window_start: 1}
output: {path: /proc}
