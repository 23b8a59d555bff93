# unknown key in a section
base: ../../configs/paper/scenario.yaml
vehicle: {mass: 1.6, wingspan: 2}
