base: c54.yaml
