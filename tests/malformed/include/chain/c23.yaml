base: c24.yaml
