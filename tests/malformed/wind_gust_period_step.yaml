# only the 1-cosine gust repeats
base: ../../configs/paper/scenario.yaml
wind: {model: gust, gust: {shape: step, period: 5}}
