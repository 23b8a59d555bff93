# non-positive gain k2
base: ../../configs/paper/scenario.yaml
controller: {gains: {k2: -4}}
