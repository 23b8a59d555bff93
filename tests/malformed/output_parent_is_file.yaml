# the output's directory is a regular file (the runner's SENTINEL in its working directory)
base: ../../configs/paper/scenario.yaml
duration: 2
metrics: {window_start: 1}
output: {path: SENTINEL/x.h5}
