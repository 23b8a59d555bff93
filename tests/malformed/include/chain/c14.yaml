base: c15.yaml
