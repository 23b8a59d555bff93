base: c51.yaml
