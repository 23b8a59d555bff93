# An alias that refers to the section it is inside (issue 12).
base: ../../configs/paper/scenario.yaml
duration: 1
metrics: {window_start: 0.5}
controller: &c {gains: *c}
