# output rate x duration too large
base: ../../configs/paper/scenario.yaml
duration: 100000
output: {rate: 1000}
