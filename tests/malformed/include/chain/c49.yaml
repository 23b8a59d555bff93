base: c50.yaml
