# a tab used for indentation
base: ../../configs/paper/scenario.yaml
controller:
	type: bs
