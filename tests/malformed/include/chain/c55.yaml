base: c56.yaml
