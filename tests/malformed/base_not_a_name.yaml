# base given as a mapping
base: {file: scenario.yaml}
