# wind.model csv without a file
base: ../../configs/paper/scenario.yaml
wind: {model: csv}
