base: c29.yaml
