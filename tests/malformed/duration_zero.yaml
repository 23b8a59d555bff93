# zero duration
base: ../../configs/paper/scenario.yaml
duration: 0
