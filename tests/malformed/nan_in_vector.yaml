# NaN inside a vector
base: ../../configs/paper/scenario.yaml
initial: {velocity: [0, NaN, 0]}
