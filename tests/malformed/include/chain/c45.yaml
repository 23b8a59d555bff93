base: c46.yaml
