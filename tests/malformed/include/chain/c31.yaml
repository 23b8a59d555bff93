base: c32.yaml
