base: c69.yaml
