# waypoints belong to min_snap, not to hover
base: ../../configs/paper/scenario.yaml
trajectory: {type: hover, waypoints: [[0, 0, -1], [1, 0, -1]]}
