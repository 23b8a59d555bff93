# wind CSV that does not exist
base: ../../configs/paper/scenario.yaml
wind: {model: csv, csv: {path: no_such_wind.csv}}
