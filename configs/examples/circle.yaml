# A 1 m circle every 8 s with yaw regulated to 0.
base: ../paper/scenario.yaml
name: circle
duration: 30
trajectory: {type: circle, radius: 1.0, center: [0, 0, -1], period: 8}
initial: {position: [1, 0, -1]}
controller: {yaw: {law: regulate}}
metrics: {window_start: 10}
output: {path: out/circle.h5}
