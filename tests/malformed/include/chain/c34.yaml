base: c35.yaml
