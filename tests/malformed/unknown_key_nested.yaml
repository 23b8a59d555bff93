# unknown key two levels down
base: ../../configs/paper/scenario.yaml
controller:
  gains:
    k1: 4
    k7: 4
