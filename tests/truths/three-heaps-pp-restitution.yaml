# A planted heap cause on the three-heap layout (tests/test_workflow_heap_causes.py): the
# particle-particle restitution at 0.5 times the drop-calibrated one. The magnitude is the one of
# the layout's emulated power table with the highest rate of all three test conditions (named,
# inside the interval, held-out gain >= 2): 0.851 [0.827, 0.873] of 1000 datasets
# (docs/heap-causes.md, "Three heap conditions"). Seed 2, fixed before its heaps were run: no
# design run's and not the null's.
dataset: three-heaps-pp-restitution
extension: pp_restitution
value: 0.5
seed: 2
conditions:
  rubber_fraction: [0.0, 0.5, 0.75]
observables: [angle_lab, sand_fraction_inner, sand_fraction_outer]
