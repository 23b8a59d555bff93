base: c67.yaml
