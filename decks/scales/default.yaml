# Default scale: what `snakemake --cores 2` reproduces.
scale: default
restitution:
  zeta_points: 12
