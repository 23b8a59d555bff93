# list where a section is expected
base: ../../configs/paper/scenario.yaml
sensors:
  position: [0.01, 50, 0.04]
