# unclosed flow mapping at the end of the file
base: ../../configs/paper/scenario.yaml
duration: 30
controller: {type: bs
