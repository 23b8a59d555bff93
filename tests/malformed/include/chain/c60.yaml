base: c61.yaml
