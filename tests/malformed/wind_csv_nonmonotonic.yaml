# wind CSV with a bad row (nonmonotonic)
base: ../../configs/paper/scenario.yaml
wind: {model: csv, csv: {path: wind_csv_nonmonotonic.csv}}
