base: c11.yaml
