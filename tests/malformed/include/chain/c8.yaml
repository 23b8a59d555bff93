base: c9.yaml
