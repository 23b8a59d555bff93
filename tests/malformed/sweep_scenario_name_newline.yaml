# A scenario name with a newline (issue 12) breaks run records.
controllers: [bs]
scenarios:
  - {name: "a\nb", file: ../../configs/paper/scenario.yaml}
