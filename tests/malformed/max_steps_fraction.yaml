# fractional step count
base: ../../configs/paper/scenario.yaml
integrator: {max_steps: 1000.5}
