base: c38.yaml
