base: c18.yaml
