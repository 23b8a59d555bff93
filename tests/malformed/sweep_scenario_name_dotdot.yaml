# A scenario name ".." (issue 12) puts records outside runs/.
controllers: [bs]
scenarios:
  - {name: "..", file: ../../configs/paper/scenario.yaml}
