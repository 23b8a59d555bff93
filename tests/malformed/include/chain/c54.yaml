base: c55.yaml
