base: c7.yaml
