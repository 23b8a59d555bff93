# vehicle.rotors must be a list of rotor mappings
base: ../../configs/paper/scenario.yaml
vehicle: {rotors: 3}
