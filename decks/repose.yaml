# Repose study: funnel heaps and the angle of repose (paper section "Angle of Repose",
# Figures 6-7, Tables 1-2). Materials come from decks/materials.yaml, restitution from the
# restitution study's mapping; particle counts and seeds from the scale (decks/scales/).

# Figure 6: two cones; the outlet (15 mm) 60 mm above the glass base as in the paper; the cone
# sizes are not in the paper: chosen to hold 12,000 particles of 1.54-2 mm (insert/pack places
# non-overlapping spheres at random, about 35 % solid: a 91 cm3 funnel held only 7560).
funnel:
  outlet_diameter: 0.015     # m
  outlet_height: 0.060       # m
  cones:                     # bottom to top
    - {top_diameter: 0.030, height: 0.020}
    - {top_diameter: 0.090, height: 0.060}
  bands_per_cone: 4
  segments: 48
# A heap of more particles (of the size set below) than this: the top cone is extended along its own
# slope until the funnel's volume grows in proportion (the finite-size series' 24,000-particle heaps);
# outlet, outlet height and lower cone stay, so the discharge and the fall to the base are the same.
funnel_capacity_particles: 12000

heap:
  particle_diameters: [1.54e-3, 1.655e-3, 1.77e-3, 1.885e-3, 2.0e-3]   # m, equal numbers per size
  contact: {model: hertz, rolling: epsd2}
  restitution_mapping: calibrated     # paper | calibrated (results/restitution/calibration.csv)
  # Cost shortcuts, each tested by the paired equivalence study (decks/equivalence.yaml, whose
  # reference undoes them; results/equivalence/heap_shortcuts.csv); only the bins are in:
  timestep:
    # of the smallest particle's Rayleigh time. 0.2 was tested and left out: its powered test (18 new
    # pairs per case) passed 15 of 16, the sand heap's laboratory angle not resolved
    # (results/equivalence/powered.csv; README, equivalence study).
    rayleigh_fraction: 0.15
    rayleigh_limit: 0.2               # a larger fraction fails the run
    hertz_limit: 0.125                # of the Hertz collision time at the fastest particle: at least 8 steps per collision
  # Pa: heap particles stiffer than this are simulated at it (1.0e6: sand 1e7 -> 1e6, a 3.2x larger
  # step). Left out (null): capped alone, the mixture's Cs was not resolved within 0.03 of the
  # reference at 6 seeds (results/equivalence/bisect.csv; README, equivalence study).
  youngs_modulus_cap: null
  # cutoff | half_cutoff (LIGGGHTS's default): bin size of the neighbour search. In on a trajectory
  # test (the same forces until round-off); its paired test is 14 of 16 at 6 pairs, the laboratory
  # angle not resolved (README, equivalence study).
  neighbor_bins: cutoff
  insertion_clearance: 1.0e-3         # m, insertion region inside the funnel walls
  min_insert_fraction: 0.97           # fewer inserted particles than this fraction fails the run
  base_radius: 0.15                   # m, the glass base disc; particles rolling off it are removed and counted
  chunk_time: 0.01                    # s between settling checks
  snapshot_interval: 0.05             # s between VTK snapshots
  fill: {rest_speed: 0.01, max_time: 1.5}                  # m/s, s
  discharge: {rest_speed: 0.003, min_time: 0.2, max_time: 8.0}

# Rolling friction calibrated by root-finding over heaps (mean over the scale's seeds) so that the
# angle read by the measurement's own operator (decks/measured/repose.yaml: `operator`) matches it. Only cases with a measured angle can be
# calibrated: the paper's Table 2 (rubber, mixture) is missing, so rubber keeps Table 1's value and
# the mixture's angle is reported as a prediction.
calibration:
  cases: [sand]
  rolling_friction_range: [0.2, 1.2]
  angle_tolerance_deg: 1.0        # a mean over 3 seeds is itself uncertain by about 2 degrees
  max_evaluations: 5

analysis:
  disagreement_deg: 1.5    # slicing and cone-fit angles further apart than this are flagged

cases:
  - {id: sand, composition: {sand: 1.0}, measured: sand}
  - {id: rubber, composition: {rubber: 1.0}, measured: rubber}
  - {id: mixture, composition: {sand: 0.5, rubber: 0.5}, measured: mixture}
