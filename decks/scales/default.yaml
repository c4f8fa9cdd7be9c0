# Default scale: what `snakemake --cores 2` reproduces.
scale: default
restitution:
  zeta_points: 12
repose:
  particles: 4000       # per heap
  seeds: 3            # replicate heaps per case: every angle is a mean over them
  ranks: 2            # MPI ranks per heap (threads of the job)
