# Paper scale: the paper's sizes (12,000 particles per heap); hours on 2 cores.
scale: paper
restitution:
  zeta_points: 24
repose:
  particles: 12000       # per heap
  seeds: 3            # replicate heaps per case: every angle is a mean over them
  ranks: 2            # MPI ranks per heap (threads of the job)
  size_study:         # angle against particle count (shows which scale has a slope)
    case: sand
    particles: [1500, 3000, 6000, 12000]
    seeds: 1
segregation:
  seeds: 6            # mixture heaps truncated and measured (the first repose seeds are reused)
parametric:
  particles: 12000    # per heap
  seeds: 3
  ranks: 2
  stiffness_scale: 1.0      # the paper's moduli: 1e8 Pa, case 3's A 1e10 Pa (hard_particles)
  stiffness_check: [1.0e-3, 1.0e-2, 1.0e-1, 1.0]
equivalence:
  seeds: 6            # paired seeds per case: heaps with the shortcuts and with the reference decks
  margin_factor: 1     # the margins as stated
  sweep_seeds: 3       # per value of decks/equivalence.yaml's sweeps (the first reference seeds)
  pair_rule_seeds: 6   # per unlike-pair rule, as the default scale
  powered_seeds: 24    # seeds 6-23, as the default scale; rerun power.csv at this scale to check it
diagnosis:
  particles: 12000     # the paper's heap size
  heap_amount: solid_volume   # a candidate that changes the sizes keeps the heap's solid volume (one funnel load), not its count
  seeds: 3             # of the baseline at every measured condition, and of a drop design point
  design_heap_seeds: 2   # heaps per spaced design point beside the replicated baseline: 1 moves the results (README, the design's cost)
  ranks: 2             # MPI ranks per heap
  design_points: 4     # spaced over each candidate's range, plus the baseline
  replicates: 3        # simulations per synthetic measured value (the paper's 3 repetitions)
  heap_proposals: false
  in_default_target: true   # the paper's data against every candidate at 12,000 particles
  size_check_particles: null   # already the paper's heap size
