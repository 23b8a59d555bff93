base: c70.yaml
