base: c43.yaml
