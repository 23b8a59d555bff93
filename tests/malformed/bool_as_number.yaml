# boolean given as 1
base: ../../configs/paper/scenario.yaml
output: {reference_derivatives: 1}
