# misspelt section name
base: ../../configs/paper/scenario.yaml
intergrator: {rtol: 1.0e-6}
