# non-positive gain k_df
base: ../../configs/paper/scenario.yaml
controller: {gains: {k_df: -0.5}}
