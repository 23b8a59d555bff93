base: c14.yaml
