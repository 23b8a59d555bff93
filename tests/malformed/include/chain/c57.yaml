base: c58.yaml
