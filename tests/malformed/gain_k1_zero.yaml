# non-positive gain k1
base: ../../configs/paper/scenario.yaml
controller: {gains: {k1: 0}}
