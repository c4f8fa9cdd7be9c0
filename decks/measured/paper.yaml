# The paper's measured data in the one form of every dataset (post/measured.py; checked by
# `python -m post.measured decks/measured/paper.yaml`). Derived from decks/measured/restitution.yaml,
# repose.yaml and segregation.yaml, which the calibration reads; tests/test_measured_data.py checks
# that the values here are theirs.
#
# Only what the paper's text states is listed. Left out, never invented:
#  - the per-drop rebounds (Figure 4) and Table 2 (the rubber and mixture angles): not in the text;
#  - the heaps' heights and base radii: the text gives only the angle;
#  - alpha and the damping ratios (Eq. 1-2): computed from the rebound heights, not measured;
#  - Cs: Eq. (5) of the two sand fractions below; listing it too would count them twice;
#  - the paper's own simulated values (31.4 deg; 0.6600 and 0.3909): simulations, not measurements.
# The release height is a condition (340 mm, read on the scale board; decks/measured/restitution.yaml
# assumes 1.0 mm for its uncertainty, which enters through the simulation, not here).
dataset: paper
source: Wang, Deng, Taheri, "Digital image processing on segregation of rubber sand mixture"
measurements:
  # Section "Damping Ratio": silica beads (the sand's material) and rubber beads, r = 5 mm,
  # released at H = 340 mm onto a glass board; 4 beads x 3 drops each.
  - study: restitution
    observable: rebound_height
    conditions: {material: sand, drop_height: 340.0}
    value: 170.0
    # Standard uncertainty of the mean: hypot(sd / sqrt(12), reading) = hypot(0.3 / sqrt(12), 1.0)
    uncertainty: 1.0037
    unit: mm
    basis: >-
      paper text, mean of 12 drops of silica beads; uncertainty of the mean from the stated sd 0.3
      (per drop, unit assumed mm) over 12 drops, combined with an assumed 1.0 mm reading
      uncertainty of the 60 fps video on the scale board
  - study: restitution
    observable: rebound_height
    conditions: {material: rubber, drop_height: 340.0}
    value: 31.9
    # hypot(0.16 / sqrt(12), 1.0)
    uncertainty: 1.0011
    unit: mm
    basis: >-
      paper text, mean of 12 drops of rubber beads; uncertainty of the mean from the stated sd 0.16
      (per drop, unit assumed mm) over 12 drops, combined with an assumed 1.0 mm reading
      uncertainty of the 60 fps video on the scale board
  # Section "Angle of Repose": each heap measured 3 times, "recording the height and diameter at
  # two directions", i.e. atan(2H/D), the laboratory operator.
  - study: repose
    observable: angle_lab
    conditions: {rubber_fraction: 0.0}
    value: 31.1
    uncertainty: 1.0
    unit: deg
    basis: paper text, sand heap, 3 repetitions; uncertainty assumed (not stated)
  # Section "Segregation Ratio": DIP of the plan view of the truncated 50/50 heap (stated in
  # percent: 69.86 % and 32.09 %).
  - study: segregation
    observable: sand_fraction_inner
    conditions: {rubber_fraction: 0.5}
    value: 0.6986
    uncertainty: 0.02
    unit: fraction
    basis: paper text, central circle; uncertainty assumed (DIP of one heap, not stated)
  - study: segregation
    observable: sand_fraction_outer
    conditions: {rubber_fraction: 0.5}
    value: 0.3209
    uncertainty: 0.02
    unit: fraction
    basis: paper text, peripheral ring; uncertainty assumed (DIP of one heap, not stated)
