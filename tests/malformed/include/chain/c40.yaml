base: c41.yaml
