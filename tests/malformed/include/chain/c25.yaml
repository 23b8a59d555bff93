base: c26.yaml
