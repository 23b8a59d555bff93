# a reference CSV that does not exist
base: ../../configs/paper/scenario.yaml
trajectory: {type: csv, path: no_such_path.csv}
