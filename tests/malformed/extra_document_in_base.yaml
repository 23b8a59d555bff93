# base: names a file holding two YAML documents (issue 12).
base: include/two_documents.yaml
duration: 1
metrics: {window_start: 0.5}
