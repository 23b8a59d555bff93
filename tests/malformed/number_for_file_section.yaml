# a number where a section (or its file name) is expected
base: ../../configs/paper/scenario.yaml
vehicle: 5
