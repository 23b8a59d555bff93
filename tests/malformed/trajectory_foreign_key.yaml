# a type change replaces the trajectory: figure8 keys are not inherited, circle's own key is unknown to hover
base: ../../configs/paper/scenario.yaml
trajectory: {type: hover, position: [0, 0, -1], period: 10}
