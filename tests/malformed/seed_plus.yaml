# Seed spellings (issue 12): no sign.
base: ../../configs/paper/scenario.yaml
seed: '+1'
