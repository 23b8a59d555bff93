# A second YAML document after the first (issue 12): silently dropped today.
base: ../../configs/paper/scenario.yaml
duration: 1
metrics: {window_start: 0.5}
---
duration: -1
