# Restitution study: bead drop tests (paper section "Damping Ratio", Eq. 1-2, Figures 4-5).
# Heights are heights of the bead's centre above the base (Eq. 2 subtracts r from both).

drop_test:
  bead_radius: 5.0e-3        # m
  drop_height: 0.340         # m, H
  timestep:                  # the time step is derived from the materials, never set by hand:
    rayleigh_fraction: 0.1   #   at most this fraction of the bead's Rayleigh time
    contact_fraction: 0.005  #   and of the Hertz impact duration (200 steps resolve an impact)
  rayleigh_limit: 0.2        # a run above this fraction of the Rayleigh time fails
  samples_per_contact: 20    # trajectory samples per impact duration
  chunk_time: 0.01           # s between checks for the apex
  max_time: 2.0              # s; no apex by then fails the job
  contact: {model: hertz, rolling: epsd2}

# Calibration against the measured rebounds (decks/measured/restitution.yaml), with the
# study's own materials (decks/materials.yaml): the bead is the material, the base is the wall.
calibration:
  mappings: [paper, calibrated]   # paper: input e = alpha (Eq. 1-2); calibrated: root-finding
  xtol: 1.0e-5                    # tolerance on e of the root-finding
  cases:
    - {id: sand, material: sand, measured: silica}
    - {id: rubber, material: rubber, measured: rubber}

# Figure 5: alpha (Eq. 2) of simulated drops against the damping ratio, for the paper's contact
# models, densities and stiffnesses; the bead and the base are the same material. LIGGGHTS accepts
# e > 0.05 only, i.e. zeta < 0.69: the simulated range ends there (Eq. 1 is drawn to 0.95).
sweep:
  zeta_min: 0.0
  zeta_max: 0.68             # the number of points is set by the scale (decks/scales/)
  friction: {sliding_friction: 0.3, rolling_friction: 0.0}   # irrelevant to a vertical drop
  series:
    - {id: hooke-rho1300-E1e7, contact_model: hooke, density: 1300, youngs_modulus: 1.0e7, poisson_ratio: 0.3}
    - {id: hooke-rho1300-E1e9, contact_model: hooke, density: 1300, youngs_modulus: 1.0e9, poisson_ratio: 0.3}
    - {id: hooke-rho2600-E1e7, contact_model: hooke, density: 2600, youngs_modulus: 1.0e7, poisson_ratio: 0.3}
    - {id: hooke-rho2600-E1e9, contact_model: hooke, density: 2600, youngs_modulus: 1.0e9, poisson_ratio: 0.3}
    # Hertz stiffness as the paper gives it: shear modulus G and Poisson's ratio (E = 2G(1+nu))
    - {id: hertz-rho1300-G3e7, contact_model: hertz, density: 1300, shear_modulus: 3.0e7, poisson_ratio: 0.5}
    - {id: hertz-rho1300-G3e10, contact_model: hertz, density: 1300, shear_modulus: 3.0e10, poisson_ratio: 0.3}
    - {id: hertz-rho2600-G3e7, contact_model: hertz, density: 2600, shear_modulus: 3.0e7, poisson_ratio: 0.5}
    - {id: hertz-rho2600-G3e10, contact_model: hertz, density: 2600, shear_modulus: 3.0e10, poisson_ratio: 0.3}
