base: c23.yaml
