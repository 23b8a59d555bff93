# unknown disturbance model
base: ../../configs/paper/scenario.yaml
disturbance: {model: gust}
