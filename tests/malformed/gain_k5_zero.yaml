# non-positive gain k5
base: ../../configs/paper/scenario.yaml
controller: {gains: {k5: 0}}
