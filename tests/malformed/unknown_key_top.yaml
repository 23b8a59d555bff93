# unknown key at the top level
base: ../../configs/paper/scenario.yaml
colour: red
