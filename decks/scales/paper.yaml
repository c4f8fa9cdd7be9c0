# Paper scale: the paper's sizes (12,000 particles per heap); hours on 2 cores.
scale: paper
restitution:
  zeta_points: 24
