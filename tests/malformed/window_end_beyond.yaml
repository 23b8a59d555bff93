# metrics window ends after the run
base: ../../configs/paper/scenario.yaml
metrics: {window_end: 60.5}
