base: c48.yaml
