base: c44.yaml
