# a section file with a bad value: the error names the section file
base: ../../configs/paper/scenario.yaml
vehicle: include/bad_vehicle.yaml
