base: c36.yaml
