# Candidate causes of a misfit between the calibrated simulation and measured data: named physical
# hypotheses of the measured-data diagnosis (post/extensions.py, post/diagnosis_study.py; README,
# "Measured-data diagnosis"). Each has one parameter, its baseline value (the studies' model), the
# range the diagnosis searches, and the change it makes to the decks. The names and parameters are
# post/measured.py's CANDIDATES; a candidate added there and here that only changes table values
# needs no code.
#
# change (exactly one kind):
#   materials: PATH | [PATH, ...]  the parameter written at PATH(s) of decks/materials.yaml;
#                                  "pairs[a,b].prop" is the explicit a-b pair value of prop
#   heap_span: FIELD               decks/repose.yaml heap.FIELD (a size list) stretched about its
#                                  mean so that largest / smallest = the parameter
#   model: FEATURE                 a model feature of post/extensions.py MODEL_FEATURES, identity at
#                                  its baseline (the studies' decks are the baseline's)
#   contact: a contact-model keyword switched on in the heap block when the value differs from
#            the baseline (cohesion: sjkr), so that the baseline's decks stay the studies' decks
#
# baseline: `tables` takes a materials or heap_span baseline from the tables (defined once: it
# follows an edit of decks/materials.yaml or decks/repose.yaml); a number written instead is
# checked against them. A model feature's baseline is its identity, written as a number.
# Ranges are choices, stated beside each; the design (post/diagnosis.py design_points) spaces the
# scale's diagnosis.design_points over the range and adds the baseline.

candidates:
  size_ratio:
    # rubber diameters = the size set x the ratio (relative width kept); the experiment sieved both
    # materials to 1.18-2.36 mm, but a shredded rubber's sieve size is not its sphere diameter
    baseline: 1.0
    range: [0.6, 1.6]
    change: {model: rubber_diameter_scale}
  polydispersity:
    # largest / smallest diameter of the size set, mean kept: 2.0 / 1.54 = 1.30 simulated, the
    # experiment's sieve 2.36 / 1.18 = 2.0
    baseline: tables
    range: [1.1, 2.4]
    change: {heap_span: particle_diameters}
  rubber_density:
    # kg/m3; crumb rubber 1100-1300, with embedded steel or mineral filler up to about 2000
    baseline: tables
    range: [1000.0, 2600.0]
    change: {materials: materials.rubber.density}
  cross_friction:
    # sand-rubber sliding friction; the baseline is the pair rule's (the mean of 0.31 and 0.6: 0.455)
    baseline: tables
    range: [0.1, 0.9]
    change: {materials: "pairs[sand,rubber].sliding_friction"}
  cohesion:
    # J/m3, SJKR cohesion energy density of every particle contact (moisture, fines), the funnel's
    # and the base's included. Measured on 1500-particle mixtures (50 % and 75 % rubber, the one
    # funnel of every scale): at 1000 all 6 heaps ran (angle +5 to +8 degrees); at 1500 14-24
    # particles stay stuck in the funnel, at 3000 the outlet jams, at 1e4 LIGGGHTS stops (lost atoms)
    baseline: tables
    range: [0.0, 1000.0]
    change:
      materials: [materials.sand.cohesion_energy_density, materials.rubber.cohesion_energy_density]
      contact: {cohesion: sjkr}
  pp_restitution:
    # particle-particle restitution / the drop-calibrated particle-wall value (the studies use one e
    # per material for both); the range's top keeps sand's e (0.70) below 1
    baseline: 1.0
    range: [0.4, 1.4]
    change: {model: particle_restitution_factor}
  speed_dependent_restitution:
    # e(v) = e_cal (v / v_cal)**-p: v_cal the calibration drop's impact speed (decks/restitution.yaml);
    # viscoelastic contacts give p > 0 (Kuwabara-Kono: e falls with impact speed)
    baseline: 0.0
    range: [0.0, 0.3]
    change: {model: restitution_speed_exponent}
