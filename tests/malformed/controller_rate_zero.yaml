# zero controller rate
base: ../../configs/paper/scenario.yaml
controller: {rate: 0}
