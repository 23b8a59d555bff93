# mapping where a number is expected
base: ../../configs/paper/scenario.yaml
duration: {seconds: 30}
