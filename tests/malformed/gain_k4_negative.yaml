# non-positive gain k4
base: ../../configs/paper/scenario.yaml
controller: {gains: {k4: -0.1}}
