# The SE(3) baseline's two gain sets on the paper scenario, 20 paired seeds (the same base seed
# as table1.yaml, so the same wind and noise): Lee's example scaled to this vehicle (the default)
# and RotorPy's defaults scaled to this vehicle (se3_rotorpy.yaml). docs/baselines.md.
name: se3-presets
controllers: [se3]
scenarios:
  - name: paper-lee
    file: ../paper/scenario.yaml
  - name: paper-rotorpy
    file: se3_rotorpy.yaml
seeds: 20
base_seed: 2020
output: results/se3-presets
