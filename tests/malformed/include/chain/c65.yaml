base: c66.yaml
