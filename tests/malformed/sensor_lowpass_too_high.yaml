# low-pass cutoff at the Nyquist frequency
base: ../../configs/paper/scenario.yaml
sensors: {attitude: {lowpass_cutoff: 125}}
