base: c47.yaml
