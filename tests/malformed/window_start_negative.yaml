# negative metrics window start
base: ../../configs/paper/scenario.yaml
metrics: {window_start: -1}
