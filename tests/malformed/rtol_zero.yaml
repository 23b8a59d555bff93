# rtol out of range (zero)
base: ../../configs/paper/scenario.yaml
integrator:
  rtol: 0
