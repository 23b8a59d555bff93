# noise and delay on a channel read continuously (rate 0)
base: ../../configs/paper/scenario.yaml
sensors:
  position: {rate: 0}
