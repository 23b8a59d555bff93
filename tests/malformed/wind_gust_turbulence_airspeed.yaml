# the gust's airspeed is wind.gust.airspeed, not the turbulence section's
base: ../../configs/paper/scenario.yaml
wind:
  model: gust
  turbulence: {airspeed: 10}
  gust: {length: 30}
