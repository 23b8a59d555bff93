# a section file that is the including file itself
base: ../../configs/paper/scenario.yaml
vehicle: circular_section.yaml
