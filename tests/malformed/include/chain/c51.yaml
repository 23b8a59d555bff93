base: c52.yaml
