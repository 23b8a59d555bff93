# an output path that cannot be created (detected by `run` before simulating)
base: ../../configs/paper/scenario.yaml
duration: 2
metrics: {window_start: 1}
output: {path: /proc/forbidden/x.h5}
