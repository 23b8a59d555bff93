# unknown turbulence severity
base: ../../configs/paper/scenario.yaml
wind: {model: dryden, turbulence: {severity: extreme}}
