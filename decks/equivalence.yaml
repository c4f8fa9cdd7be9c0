# Equivalence study: the heap shortcuts of decks/repose.yaml (a larger time step, the sand
# modulus capped, cutoff-sized neighbour bins) are accepted only if the heaps they give are
# equivalent to the heaps of the reference procedure below, on the SAME seeds (same packings):
# per seed, shortcut minus reference, two one-sided tests (TOST) against the margins.
# The change is accepted when every observable of every case passes (an intersection-union
# test: its error rate is alpha without a multiplicity correction). Seeds come from the scale.

# The reference: the repose table's heap block with these entries replaced (the decks before
# the shortcuts).
reference:
  timestep: {rayleigh_fraction: 0.15, rayleigh_limit: 0.2, hertz_limit: 1.0}
  youngs_modulus_cap: null
  neighbor_bins: half_cutoff

# Each candidate shortcut alone against the reference (the sweep case, every seed): which of them
# moves what. A candidate that does not pass is left out of decks/repose.yaml.
bisect: {rayleigh_fraction: 0.2, youngs_modulus_cap: 1.0e6}   # both left out of decks/repose.yaml (README)

# One shortcut tested with enough pairs to resolve it (`snakemake --cores 2 powered`): new pairs only,
# the scale's seeds from equivalence.seeds (the pilots') to equivalence.powered_seeds - 1, their number
# chosen from results/equivalence/power.csv (the power of the paired test against the number of pairs,
# from the bisection's and the shortcut test's pilot spreads). One setting: rayleigh_fraction,
# youngs_modulus_cap or neighbor_bins (cutoff | half_cutoff), changed from the reference.
powered: {rayleigh_fraction: 0.2, cases: [mixture, sand]}

cases: [sand, mixture]    # decks/repose.yaml cases; rolling friction: the materials table's values
alpha: 0.05               # TOST level: the 90 % interval of the paired difference lies inside the margins

# Equivalence margins of the paired difference (shortcut - reference): the smallest change that
# would matter to a study's conclusion. Scales may widen them (decks/scales/*.yaml).
margins:
  angle_slicing_deg: 1.0         # the calibration's own tolerance
  angle_conefit_deg: 1.0
  angle_lab_deg: 1.0             # the laboratory's 2H/D reading, the operator of the measured angle
  apex_height_mm: 1.0            # about half a particle diameter
  base_radius_mm: 1.5            # R, the area-equivalent outline radius seen from above (segregation)
  rolled_off_fraction: 0.005     # of the inserted particles
  scattered_fraction: 0.01       # particles not connected to the heap body
  Cs_plan_view: 0.03             # mixture cases only: Eq. (5) by plan-view area (what DIP sees)
  Cs_volume: 0.03                # ... and by volume

# Where the shortcuts hold: each setting swept alone from the reference on the scale's
# sweep_seeds (the first reference seeds: paired). An observable holds at a value while its
# paired difference from the reference is equivalent (TOST) within the reference heaps' own
# seed-to-seed standard deviation; results/equivalence/sweep_limits.csv names the last value
# where every observable holds.
sweeps:
  case: mixture
  rayleigh_fraction: [0.2, 0.25, 0.3, 0.4]           # of the Rayleigh time, at the reference modulus
  youngs_modulus_cap: [3.0e6, 1.0e6, 3.0e5, 1.0e5]   # Pa, at the reference time-step fraction
  observables: [angle_slicing_deg, angle_lab_deg, base_radius_mm, sand_fraction_inner, sand_fraction_outer]

# Unlike-pair rules: the paper gives no rule for the sand-rubber pair; decks/materials.yaml's
# pair_rules are a choice (restitution min, frictions mean). Each rule here replaces them for
# restitution and both frictions, on the reference procedure and the scale's pair_rule_seeds (paired
# with the reference heaps of the same seeds), tested against the margins above: results/equivalence/pair_rules.csv says
# which observables depend on the choice (`snakemake --cores 2 pair_rules`).
pair_rules:
  case: mixture
  rules: [max, mean, harmonic_mean]
