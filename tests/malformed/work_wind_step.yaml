# Work estimate (issue 12): 1e5 s of wind at 1e-6 s steps is 1e11 wind steps.
base: ../../configs/paper/scenario.yaml
duration: 100000
wind: {step: 1e-6}
