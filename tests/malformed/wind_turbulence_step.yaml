# a wind step beyond the shortest turbulence time scale L_w / V = 3.048 m / 15 m/s
base: ../../configs/paper/scenario.yaml
wind: {model: dryden, step: 0.5}
