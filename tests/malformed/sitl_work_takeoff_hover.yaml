# SITL: a 600 s take-off hover counts in the work estimate
base: ../../configs/sitl/2019.yaml
duration: 1
metrics: {window_start: 0.5}
limits: {max_work: 1e7}
sitl:
  procedure: {enabled: true, hover_duration: 600}
