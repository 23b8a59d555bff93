# base names a file that does not exist
base: does_not_exist.yaml
duration: 10
