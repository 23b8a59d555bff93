base: c27.yaml
