# Parametric study (paper section "Parametric Study", Table 3, Figures 15-16): mixtures of two
# ingredients A and B in equal volume and equal sizes, one property differing per case. Heaps use
# the repose study's funnel and procedure (decks/repose.yaml) and the wall of decks/materials.yaml.

# What Table 3 holds fixed; every ingredient starts from it.
ingredient:
  density: 1300              # kg/m3
  damping_ratio: 0.2         # zeta; LIGGGHTS's input restitution is e(zeta) of Eq. (1), its own relation
  youngs_modulus: 1.0e8      # Pa (Table 3: 1e5 kPa)
  poisson_ratio: 0.3         # not in the paper
  rolling_friction: 0.6
  sliding_friction: 0.3

# Table 3: what differs from the ingredient above.
table3:
  - {id: case1, A: {density: 2600}, B: {}}
  - {id: case2, A: {}, B: {damping_ratio: 0.4}}
  - {id: case3, A: {youngs_modulus: 1.0e10}, B: {}}     # 1e7 kPa: hard_particles, a 10x smaller time step
  - {id: case4, A: {rolling_friction: 0.3}, B: {}}
  - {id: case5, A: {}, B: {sliding_friction: 0.6}}

# Figure 16: density ratio rho_A / rho_B against the sliding friction of both ingredients.
density_friction:
  density_ratios: [1, 2, 3, 4, 5]
  sliding_frictions: [0.3, 0.4, 0.5]

# The paper's argument ("Angle of Repose": stiffness has negligible impact, Chung 2006, Ai 2010)
# tested: this case repeated with every ingredient modulus multiplied by each factor of the scale's
# parametric.stiffness_check (decks/scales/; the grids run at its parametric.stiffness_scale).
stiffness_check:
  case: case1

# The paper's results for comparison (section "Parametric Study", Figure 15 text).
paper:
  Cs: {case1: 0.1797}        # Eq. (5) as a fraction

# Margins of the claims of no effect (Cs as a fraction): each is tested by two one-sided tests at
# 5 % (post/parametric_study.py), "equivalent" only when the 90 % interval lies inside +-margin,
# otherwise "not resolved below X" (or "different" when it lies wholly outside).
claim_margins:
  marginal: 0.05    # a Table 3 case against identical ingredients: under 5 points, below a third of case 1's 17.97
  stiffness: 0.03   # Cs at a stiffness factor against the grid's factor: under 3 points, a sixth of 17.97
  paper: 0.05       # case 1 against the paper's 17.97 %: within 5 points
