base: c45.yaml
