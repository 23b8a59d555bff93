# controller rate x duration too large
base: ../../configs/paper/scenario.yaml
duration: 10000
controller: {rate: 100000}
