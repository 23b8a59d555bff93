base: ../../../configs/paper/scenario.yaml
---
duration: -1
