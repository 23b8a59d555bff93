base: c16.yaml
