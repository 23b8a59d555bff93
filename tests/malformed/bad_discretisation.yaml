# unknown discretisation
base: ../../configs/paper/scenario.yaml
controller: {discretisation: rk4}
