base: c25.yaml
