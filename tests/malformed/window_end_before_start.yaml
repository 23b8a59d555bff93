# metrics window ends before it starts
base: ../../configs/paper/scenario.yaml
metrics:
  window_start: 30
  window_end: 25
