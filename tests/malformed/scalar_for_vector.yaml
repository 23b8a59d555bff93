# scalar where a vector is expected
base: ../../configs/paper/scenario.yaml
wind: {mean: -15}
