# misspelt gain (transposed letters)
base: ../../configs/paper/scenario.yaml
controller: {gains: {k_fd: 0.5}}
