# a list where the top-level mapping is expected
- base: ../../configs/paper/scenario.yaml
- duration: 10
