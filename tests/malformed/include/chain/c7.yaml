base: c8.yaml
