# zero output rate
base: ../../configs/paper/scenario.yaml
output: {rate: 0}
