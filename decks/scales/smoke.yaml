# Smoke scale: the smallest runs that exercise every part of the workflow (CI, previews).
scale: smoke
restitution:
  zeta_points: 4
