# Default scale: what `snakemake --cores 2` reproduces.
scale: default
restitution:
  zeta_points: 12
repose:
  particles: 6000       # per heap: the smallest count whose heap has a slope (results/repose/angle_vs_particles.png)
  seeds: 3            # replicate heaps per case: every angle is a mean over them
  ranks: 2            # MPI ranks per heap (threads of the job)
  size_study:         # angle against particle count (shows which scale has a slope)
    case: sand
    particles: [1500, 3000, 6000, 12000]
    seeds: 1
segregation:
  seeds: 6            # mixture heaps truncated and measured (the first repose seeds are reused)
