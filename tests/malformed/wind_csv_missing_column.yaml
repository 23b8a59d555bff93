# wind CSV with a bad row (missing_column)
base: ../../configs/paper/scenario.yaml
wind: {model: csv, csv: {path: wind_csv_missing_column.csv}}
