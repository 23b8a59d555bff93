base: c12.yaml
