base: c13.yaml
