base: c22.yaml
