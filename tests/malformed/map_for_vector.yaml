# mapping where a vector is expected
base: ../../configs/paper/scenario.yaml
trajectory: {center: {x: 1, y: 0, z: -0.85}}
