base: c19.yaml
