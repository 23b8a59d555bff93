# seed of 2^64
base: ../../configs/paper/scenario.yaml
seed: 18446744073709551616
