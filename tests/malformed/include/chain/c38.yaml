base: c39.yaml
