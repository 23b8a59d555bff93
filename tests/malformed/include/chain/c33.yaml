base: c34.yaml
