# a shorter run leaves the inherited window start (20 s) beyond its end
base: ../../configs/paper/scenario.yaml
duration: 10
