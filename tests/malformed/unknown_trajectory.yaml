# unknown trajectory type
base: ../../configs/paper/scenario.yaml
trajectory:
  type: spiral
