# wind.csv.path naming a device (/dev/zero was read until memory ran out)
base: ../../configs/paper/scenario.yaml
wind: {model: csv, csv: {path: /dev/zero}}
