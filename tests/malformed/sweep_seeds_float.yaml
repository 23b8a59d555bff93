# seeds given as 1e3 (issue 12): an integer count must be spelled as one.
controllers: [bs]
scenarios:
  - {name: paper, file: ../../configs/paper/scenario.yaml}
seeds: 1e3
