base: c20.yaml
