# non-positive gain k3
base: ../../configs/paper/scenario.yaml
controller:
  gains:
    k3: 0.0
