base: c30.yaml
