# noise on a continuous channel inherited from verify.yaml (rate 0 there)
base: ../../configs/verify/verify.yaml
sensors: {body_rate: {noise_std: [0.01, 0.01, 0.01]}}
