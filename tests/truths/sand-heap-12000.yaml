# A planted finite heap size: the baseline model itself, its sand heaps of 12,000 particles (twice
# the default scale's 6000; the paper's simulated heap held "more than 12,000"). The synthetic file
# states the heaps' size (heap_particles), as a laboratory would state its heaps' grain count; the
# diagnosis at 6000 particles must find that its heap is too small (tests/test_workflow_heap_size.py).
dataset: sand-heap-12000
extension: none
value: null
seed: 0
particles: 12000
conditions:
  rubber_fraction: [0.0]
observables: [angle_lab, angle_slicing]
