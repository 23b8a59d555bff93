# a file that is its own base
base: self_include.yaml
