# metrics window starts after the end of the run
base: ../../configs/paper/scenario.yaml
metrics: {window_start: 75}
