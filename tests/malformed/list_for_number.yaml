# list where a number is expected
base: ../../configs/paper/scenario.yaml
controller: {rate: [250]}
