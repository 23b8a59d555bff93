base: c31.yaml
