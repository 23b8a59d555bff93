# wind CSV with a value beyond 1000 m/s (it overflowed with the mean)
base: ../../configs/paper/scenario.yaml
wind: {model: csv, csv: {path: wind_csv_huge_value.csv}}
