base: c71.yaml
