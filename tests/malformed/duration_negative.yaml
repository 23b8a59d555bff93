# negative duration
base: ../../configs/paper/scenario.yaml
duration: -60
