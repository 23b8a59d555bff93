base: c40.yaml
