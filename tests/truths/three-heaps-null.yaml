# The null of the three-heap layout (tests/test_workflow_heap_causes.py, docs/heap-causes.md): the
# baseline model's sand heap, 50/50 mixture and 25 % sand mixture (rubber fraction 0.75), each
# heap's angle and each mixture's two sand fractions; nothing to find. No drops: a heap candidate
# moves none, and an unmoved measurement only dilutes the held-out gain (docs/heap-causes.md).
# Seed 1: its sand heaps and 50/50 mixtures are those of heaps-null.yaml (one deck, one run).
dataset: three-heaps-null
extension: none
value: null
seed: 1
conditions:
  rubber_fraction: [0.0, 0.5, 0.75]
observables: [angle_lab, sand_fraction_inner, sand_fraction_outer]
