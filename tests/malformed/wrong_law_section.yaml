# a PX4 key with the paper's law
base: ../../configs/paper/scenario.yaml
controller:
  px4: {MPC_XY_P: 1}
