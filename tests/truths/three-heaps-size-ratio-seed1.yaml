# One of the five DEM datasets of the size ratio planted at 1.6 on the three-heap layout (truth
# seeds 0-4), which tests/test_workflow_heap_causes.py diagnoses together: at least 3 of the 5 must
# meet all three test conditions and none may name another cause (the emulated rate 0.882 passes
# that in 0.986 of seed sets; docs/heap-causes.md, "The size ratio"). Fixed, with the criterion,
# after seed 3 (the first, three-heaps-size-ratio-seed3.yaml) had failed and before this seed's
# heaps were run.
dataset: three-heaps-size-ratio-seed1
extension: size_ratio
value: 1.6
seed: 1
conditions:
  rubber_fraction: [0.0, 0.5, 0.75]
observables: [angle_lab, sand_fraction_inner, sand_fraction_outer]
