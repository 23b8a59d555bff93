# a vehicle section file (used by bad_section_file.yaml) with a zero mass
inertia: [0.03, 0.03, 0.05]
mass: 0
