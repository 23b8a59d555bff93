base: c65.yaml
