# zero mass in the controller's model
base: ../../configs/paper/scenario.yaml
controller: {model: {mass: 0}}
