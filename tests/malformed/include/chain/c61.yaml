base: c62.yaml
