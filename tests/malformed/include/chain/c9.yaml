base: c10.yaml
