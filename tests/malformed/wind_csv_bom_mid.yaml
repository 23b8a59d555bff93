# wind CSV with a byte-order mark at the start (skipped) and one mid-file (shown)
base: ../../configs/paper/scenario.yaml
wind: {model: csv, csv: {path: wind_csv_bom_mid.csv}}
