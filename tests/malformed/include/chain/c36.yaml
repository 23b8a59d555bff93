base: c37.yaml
