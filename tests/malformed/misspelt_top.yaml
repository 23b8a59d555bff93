# misspelt top-level key
base: ../../configs/paper/scenario.yaml
duraton: 30
