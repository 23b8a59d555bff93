# a section given as a file name that does not exist
base: ../../configs/paper/scenario.yaml
vehicle: ../../configs/vehicles/nonexistent.yaml
