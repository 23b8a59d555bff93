# rtol out of range (too large)
base: ../../configs/paper/scenario.yaml
integrator: {rtol: 0.5}
