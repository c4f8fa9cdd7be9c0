# Default scale: what `snakemake --cores 2` reproduces.
scale: default
restitution:
  zeta_points: 12
repose:
  particles: 6000       # per heap: the smallest count whose heap has a slope (results/repose/angle_vs_particles.png)
  seeds: 3            # replicate heaps per case: every angle is a mean over them
  ranks: 1            # MPI ranks per heap: 1-rank heaps run two at a time on 2 cores
  size_study:         # angle against particle count (shows which scale has a slope)
    case: sand
    particles: [1500, 3000, 6000, 12000]
    seeds: 1
segregation:
  seeds: 6            # mixture heaps truncated and measured (the first repose seeds are reused)
parametric:
  particles: 6000     # per heap, as the repose and segregation studies
  seeds: 3            # replicate heaps per configuration
  ranks: 1            # two heaps side by side on 2 cores
  stiffness_scale: 1.0e-3   # ingredient moduli x 1e-3: 1e5 Pa (case 3's A: 1e7); tested by stiffness_check
  stiffness_check: [1.0e-3, 1.0e-2, 1.0e-1, 1.0]   # up to the paper's own moduli (x1: 20 min per heap)
equivalence:
  seeds: 6            # paired seeds per case: heaps with the shortcuts and with the reference decks
  margin_factor: 1     # the margins as stated
  sweep_seeds: 3       # per value of decks/equivalence.yaml's sweeps (the first reference seeds)
  pair_rule_seeds: 6   # per unlike-pair rule: pair_rules_power.csv gives the pairs that would resolve each observable
  powered_seeds: 24    # seeds 6-23: 18 new pairs (power.csv: the mixture's laboratory angle 0.88 at 18; sand's slicing angle 0.64)
diagnosis:
  particles: 6000      # per heap, as the studies (the smallest count with a slope)
  heap_amount: solid_volume   # a candidate that changes the sizes keeps the heap's solid volume (one funnel load), not its count
  seeds: 3             # of the baseline at every measured condition, and of a drop design point
  design_heap_seeds: 2   # heaps per spaced design point beside the replicated baseline: 1 moves the results (README, the design's cost)
  ranks: 1             # two simulations side by side on 2 cores
  design_points: 4     # spaced over each candidate's range, plus the baseline (a quadratic needs 4 points)
  replicates: 3        # simulations per synthetic measured value (the paper's 3 repetitions)
  heap_proposals: false  # proposed heaps (rubber fractions) cost a design each: drops only by default
  in_default_target: true   # the paper's data against every candidate: 92 heaps, about 4 hours on 2 cores (projected; `plan` counts them)
  size_check_particles: 12000   # the paper's heap size: a discrepancy gone there is finite size, not physics
  size_series: [6000, 12000, 24000]   # finite heap size measured and extrapolated (post.finite_size; 24,000: an extended funnel)
  size_series_seeds: [1]   # one heap at 12,000 and at 24,000 (about 4 and 23 times a 6000 heap), seed 1: the sand heap's 24,000 ran with it; the seed noise is the 6000 replicates'
  heap_ranks:          # heaps too long for one rank in a run of about three hours; every other heap keeps its deck
    - {rubber_fraction: 0.5, particles: 24000, ranks: 2}   # about 3.4 core-hours (its 12,000 heap: 2340 s); the sand's 24,000 ran on 1
