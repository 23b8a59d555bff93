base: c59.yaml
