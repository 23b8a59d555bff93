# wind CSV of comments and blank lines only (was "an empty file")
base: ../../configs/paper/scenario.yaml
wind: {model: csv, csv: {path: wind_csv_comments_only.csv}}
