# the output path given where the output section is expected
base: ../../configs/paper/scenario.yaml
output: out/run.h5
