# The summary tables each study shows in the report (`snakemake --report`), one page per table, with
# what the table holds. Keys: the study's results directory, then the table's file name without .csv.
restitution:
  calibration: >-
    The restitution calibration: per material and mapping the input restitution e, the simulated and the
    measured rebound, the relative error, and the damping ratio consistent with the measured rebound
    (zeta_from_rebound) beside the paper's reading (zeta_paper_reading).
  damping_consistency: >-
    The paper's stated damping ratios checked against its own rebound heights under its reading (Eq. 1).
  wall_reading: >-
    The calibrated e of every case under both readings of Table 1's particle-wall stiffness k_w.
repose:
  summary: >-
    Angle of repose per case by every operator (slicing, laboratory, cone fit, the paper's C2-maximum
    circle; mean over seeds and 95 % half-widths), the measured angle and its operator, the calibration,
    and the cost per heap (steps, time step, particle-steps per second, wall time).
  method_differences: >-
    Paired differences between the angle operators, per case (mean, 95 % half-width, spread).
  angle_vs_particles: >-
    The size study: every heap's angles and height against its particle count.
segregation:
  summary_stats: >-
    Sand fractions of the central circle and the ring and Cs per method, mean over seeds with 95 % half-widths.
parametric:
  table3: >-
    Table 3's cases: Cs by volume and by the plan view (means, 95 % half-widths) and the cost per heap.
  density_friction: >-
    Cs over the density ratio and sliding friction grid (Figure 16).
  stiffness_check: >-
    Cs of the check's case at each stiffness factor, and the wall time it costs.
  claims: >-
    The paper's claims tested: the statistic, its interval, the verdict (with the margin of an
    equivalence test or "not resolved below X"), and the Holm-adjusted p over the family of claims.
equivalence:
  heap_shortcuts: >-
    Paired two-one-sided tests of the shortcut decks against the reference decks, per case and observable.
  heap_shortcuts_cost: >-
    Paired ratios of LIGGGHTS steps and wall time, shortcut against reference.
  bisect: >-
    Each shortcut alone against the reference (paired tests per observable).
  sweep_limits: >-
    Per shortcut setting, the last value at which every observable stays within its seed-to-seed spread,
    by the per-value tests and by the paired trend.
  pair_rules: >-
    Paired tests of the sand-rubber pair rules against the materials table's choice.
  pair_rules_cost: >-
    Paired cost ratios of the pair-rule heaps.
  pair_rules_power: >-
    The pairs each pair rule's test would need: per rule and observable, the paired test's power
    against the number of pairs, the rule's own paired spread taken as the truth, at a true difference
    of 0 and at the observed mean; pairs_for_target: the fewest pairs reaching the target power
    (empty: not reached by the largest count listed).
  power: >-
    The paired test's power against the number of pairs: per pilot (the bisection, the shortcut test),
    variant, case and observable, the probability of declaring equivalence within the margin when the
    true difference is 0 (and when it is the pilot's mean), the pilot's spread taken as the truth;
    pairs_for_target: the fewest pairs reaching the target power.
  powered: >-
    The powered paired test of decks/equivalence.yaml's powered shortcut, on the scale's powered_seeds pairs.
  powered_cost: >-
    Paired cost ratios of the powered test's heaps.

