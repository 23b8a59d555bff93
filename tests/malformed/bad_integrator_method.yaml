# unknown integrator method
base: ../../configs/paper/scenario.yaml
integrator: {method: rk45}
