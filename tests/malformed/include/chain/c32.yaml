base: c33.yaml
