# list where a string is expected
base: ../../configs/paper/scenario.yaml
name: [a, b]
