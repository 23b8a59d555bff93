# a key of another law on top of a base with the same law: the type does not change, nothing
# is dropped, and the key is refused
base: ../../configs/paper/scenario.yaml
controller:
  se3: {k_x: [20, 20, 20]}
  type: bs
