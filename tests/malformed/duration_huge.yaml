# absurdly long run
base: ../../configs/paper/scenario.yaml
duration: 1e9
