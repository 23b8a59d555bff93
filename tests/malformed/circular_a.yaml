# a.yaml base b.yaml base a.yaml
base: circular_b.yaml
