# empty metrics window
base: ../../configs/paper/scenario.yaml
metrics: {window_end: 20}
