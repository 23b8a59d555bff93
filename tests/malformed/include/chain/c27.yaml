base: c28.yaml
