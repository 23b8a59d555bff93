# a key less indented than its siblings
base: ../../configs/paper/scenario.yaml
controller:
    type: bs
  mode: sampled
