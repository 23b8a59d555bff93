# Seed spellings (issue 12): one decimal parser for the config and --seed.
base: ../../configs/paper/scenario.yaml
seed: '0x1'
