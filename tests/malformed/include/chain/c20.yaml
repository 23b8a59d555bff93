base: c21.yaml
