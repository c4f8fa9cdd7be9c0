# The null of sand-heap-12000.yaml: the baseline model at the diagnosis's own heap size; nothing to find.
dataset: sand-heap-6000
extension: none
value: null
seed: 1
particles: 6000
conditions:
  rubber_fraction: [0.0]
observables: [angle_lab, angle_slicing]
