# Smoke scale: the smallest runs that exercise every part of the workflow (CI, previews).
scale: smoke
restitution:
  zeta_points: 4
repose:
  particles: 1500       # per heap
  seeds: 3            # replicate heaps per case: every angle is a mean over them
  ranks: 2            # MPI ranks per heap (threads of the job)
  size_study:         # angle against particle count (shows which scale has a slope)
    case: sand
    particles: [500, 1000, 1500]
    seeds: 1
segregation:
  seeds: 3            # mixture heaps truncated and measured (the first repose seeds are reused)
parametric:
  particles: 1000     # per heap: a preview of the plumbing (heaps 3-4 mm high show no segregation trend)
  seeds: 3
  ranks: 1            # two heaps side by side on 2 cores
  stiffness_scale: 1.0e-3   # ingredient moduli x 1e-3: 1e5 Pa (case 3's A: 1e7); see decks/parametric.yaml
  stiffness_check: [1.0e-3, 1.0e-2, 1.0e-1]   # the stiffness-check case at these factors
equivalence:
  seeds: 3            # paired seeds per case: heaps with the shortcuts and with the reference decks
  margin_factor: 3     # 1500-particle heaps have no slope: three times the margins, a plumbing check
  sweep_seeds: 2       # per value of decks/equivalence.yaml's sweeps (the first reference seeds)
  pair_rule_seeds: 2   # per unlike-pair rule (paired with the first reference heaps)
  powered_seeds: 5     # seeds 3-4, two new pairs: a plumbing check at this scale
diagnosis:
  particles: 1500      # heaps this small have no slope: the smoke diagnosis is for drop-test datasets
  heap_amount: solid_volume   # a candidate that changes the sizes keeps the heap's solid volume (one funnel load), not its count
  seeds: 3             # of the baseline at every measured condition, and of a drop design point
  design_heap_seeds: 3   # heaps per spaced design point: every seed, as the published smoke power tables (README, the design's cost)
  ranks: 1             # two simulations side by side on 2 cores
  design_points: 4     # spaced over each candidate's range, plus the baseline
  replicates: 3        # simulations per synthetic measured value (the paper's 3 repetitions)
  heap_proposals: false
  in_default_target: false   # a 1500-particle sand heap has no slope: no angle to diagnose
  size_check_particles: 3000   # the smoke heaps' size check (twice the particles)
  ranges:
    # measured with the particle count kept (heap_amount: particle_count), not run again under the
    # solid volume: rubber 0.6 x the sand's size: 1500-particle mixtures of 50 % and 75 % rubber have no slope
    # (2.2 mm high, under 3 diameters; at 1.0 they stand 17-21 degrees); at 1.6 the smoke funnel's
    # 15 mm outlet jams (1357 of 1500 particles left in it); 1.367 ran for all six heaps
    size_ratio: [0.9, 1.4]
