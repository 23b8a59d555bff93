base: c64.yaml
