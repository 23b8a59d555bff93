# wind CSV with a NUL byte in a field (it cut the field short)
base: ../../configs/paper/scenario.yaml
wind: {model: csv, csv: {path: wind_csv_nul.csv}}
