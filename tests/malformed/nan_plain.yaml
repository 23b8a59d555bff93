# plain nan
base: ../../configs/paper/scenario.yaml
controller:
  gains:
    k3: nan
