# negative noise std
base: ../../configs/paper/scenario.yaml
sensors:
  position: {noise_std: [0.01, -0.01, 0.01]}
