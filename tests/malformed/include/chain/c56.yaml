base: c57.yaml
