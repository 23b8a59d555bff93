# wind.csv.path naming a directory (was "an empty file")
base: ../../configs/paper/scenario.yaml
wind: {model: csv, csv: {path: include}}
