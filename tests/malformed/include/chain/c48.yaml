base: c49.yaml
