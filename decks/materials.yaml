# Materials of the study, defined once: every deck and every analysis reads them from here.
# Paper Table 1 where it gives a value; the rest is a documented choice (README, "Deck translation").
# Units: SI (kg/m3, Pa). Restitution is not listed: it comes from the restitution study's
# mapping (decks/restitution.yaml, results/restitution/calibration.csv).
gravity: 9.81               # m/s2, for every study

materials:
  sand:
    density: 2600            # Table 1
    youngs_modulus: 1.0e7    # Table 1 "effective modulus", taken as the material's Young's modulus
    poisson_ratio: 0.3       # not in the paper
    sliding_friction: 0.31   # Table 1 (Patil et al. 2010)
    rolling_friction: 0.7    # Table 1; recalibrated by the repose study
  rubber:
    density: 1300            # Table 1
    youngs_modulus: 1.0e5    # Table 1; below 5e6 Pa, so decks switch on soft_particles
    poisson_ratio: 0.45      # not in the paper; rubber is nearly incompressible
    sliding_friction: 0.6    # Table 1 (Patil et al. 2010)
    rolling_friction: 0.6    # Table 1; recalibrated by the repose study
  wall:                      # glass base and funnel walls
    stiffness: 1.0e6         # Table 1 "particle-wall stiffness k_w"; the paper gives no unit
    # How k_w is read (post/materials.py, wall_youngs_modulus; README "Units of Table 1"):
    #   youngs_modulus:        the wall's Young's modulus, 1e6 Pa (ten times softer than the sand)
    #   pfc_contact_stiffness: a PFC3D wall normal stiffness in N/m; the wall's Young's modulus is
    #                          k_w / (4 R): 5.0e7 Pa for the 5 mm drop bead, 2.8e8 Pa for a heap
    #                          particle of the mean radius 0.885 mm
    stiffness_reading: youngs_modulus
    poisson_ratio: 0.3       # not in the paper
    sliding_friction: 0.405  # Table 1 particle-wall friction, used for every particle-wall pair
    # Particle-wall rolling friction = this factor x the particle's own rolling friction (not in the
    # paper). LIGGGHTS's wall contact takes the particle radius R as effective radius (particle
    # pairs: R1 R2 / (R1 + R2), R/2 for equal sizes), so 1.0 caps the wall's rolling torque at twice
    # the particle-particle cap at the same normal force; 0.5 makes the two caps equal.
    rolling_friction_factor: 1.0

# Unlike particle pairs (sand-rubber): LIGGGHTS has no mixing rule; these rules are the choice.
pair_rules:
  restitution: min
  sliding_friction: mean
  rolling_friction: mean
  cohesion_energy_density: mean
# Explicit values override a rule, e.g.
#   - {between: [sand, rubber], sliding_friction: 0.45}
pairs: []
