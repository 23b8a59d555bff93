# controller type in the wrong case
base: ../../configs/paper/scenario.yaml
controller: {type: DOB_IBS}
