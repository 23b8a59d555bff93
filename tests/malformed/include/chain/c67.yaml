base: c68.yaml
