# a reference CSV with a time that goes back
base: ../../configs/paper/scenario.yaml
trajectory: {type: csv, path: trajectory_csv_nonmonotonic.csv}
