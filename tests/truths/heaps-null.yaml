# The null of the heap planted-effect tests (tests/test_workflow_heap_causes.py): the baseline model
# on their layout (the paper's drops, sand heap and 50/50 mixture, and the mixture's angle); nothing
# to find. Seed 1: its sand heaps are those of sand-heap-6000.yaml (one deck, one run).
dataset: heaps-null
extension: none
value: null
seed: 1
conditions:
  rubber_fraction: [0.0, 0.5]
  drop_height: [340.0]
observables: [rebound_height, angle_lab, sand_fraction_inner, sand_fraction_outer]
