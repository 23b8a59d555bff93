base: c17.yaml
