# empty output path
base: ../../configs/paper/scenario.yaml
output: {path: ""}
