# wind CSV with a bad row (nan)
base: ../../configs/paper/scenario.yaml
wind: {model: csv, csv: {path: wind_csv_nan.csv}}
