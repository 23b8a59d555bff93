base: c60.yaml
