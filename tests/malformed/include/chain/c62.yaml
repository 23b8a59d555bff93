base: c63.yaml
