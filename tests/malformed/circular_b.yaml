# b.yaml base a.yaml base b.yaml
base: circular_a.yaml
duration: 10
