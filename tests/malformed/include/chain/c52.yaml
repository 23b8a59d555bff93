base: c53.yaml
