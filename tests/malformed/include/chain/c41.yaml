base: c42.yaml
