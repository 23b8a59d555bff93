duration: 1
