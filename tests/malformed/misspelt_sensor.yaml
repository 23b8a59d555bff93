# misspelt sensor key
base: ../../configs/paper/scenario.yaml
sensors:
  position: {dealy: 0.04}
