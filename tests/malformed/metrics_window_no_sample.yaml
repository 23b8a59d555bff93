# Metrics window between two output samples (issue 12): RMSE would be NaN.
base: ../../configs/paper/scenario.yaml
metrics: {window_start: 30.001, window_end: 30.009}
