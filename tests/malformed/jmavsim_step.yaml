# jmavsim wind with a step above its time constant
base: ../../configs/paper/scenario.yaml
wind: {model: jmavsim, step: 2.5}
