# A planted segregation cause on the three-heap layout, the first of its five DEM datasets (truth
# seeds 0-4, tests/test_workflow_heap_causes.py): the rubber's diameters 1.6 times the sand's. The
# magnitude is the only one of the layout's emulated power table whose rate of all three test
# conditions (named, inside the interval, held-out gain >= 2) reaches 80 %: 0.882 [0.860, 0.901] of
# 1000 datasets, against the size ratio, the rubber density and the particle-particle restitution
# (docs/heap-causes.md, "The size ratio"); 1.5 gave 0.727. It is the top of the candidate's range
# (decks/extensions.yaml): the truth lies on the prior's boundary. Seed 3, fixed before its heaps
# were run: no design run's, not the null's. Its diagnosis named nothing (an instrument-noise draw
# of +2.3 sd on the 50/50 ring); the test then became the five datasets' rate (the other files).
dataset: three-heaps-size-ratio-seed3
extension: size_ratio
value: 1.6
seed: 3
conditions:
  rubber_fraction: [0.0, 0.5, 0.75]
observables: [angle_lab, sand_fraction_inner, sand_fraction_outer]
