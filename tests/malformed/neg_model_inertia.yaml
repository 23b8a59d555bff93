# negative inertia in the controller's model
base: ../../configs/paper/scenario.yaml
controller: {model: {inertia: [-0.03, 0.03, 0.05]}}
