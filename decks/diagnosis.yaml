# Thresholds of the measured-data diagnosis (post/diagnosis.py), stated once; schema
# post/schemas/diagnosis.schema.yaml. Every value is a choice; the reason is beside it.
#
# | threshold            | value | used by                  | meaning                                            |
# |----------------------|-------|--------------------------|----------------------------------------------------|
# | discrepancy_p        | 0.01  | name_cause               | baseline chi2 p-value below which it is wrong      |
# | flag_z               | 3     | residuals                | |z| above which a measurement is listed             |
# | decisive_log10_bayes | 2     | name_cause               | log10 Bayes factor of "decisive" evidence          |
# | min_heldout_gain     | 1.5   | name_cause               | held-out rms(z) of baseline / of the fitted model  |
# | confidence           | 0.95  | fit_parameter            | level of the fitted parameter's interval           |
# | min_noise_units      | 1     | moves, next_measurement  | a change that counts: units of the combined noise  |
# | max_prior_sd_ratio   | 0.7   | name_cause (testable)    | the others must halve the prior's variance         |
# | max_extrapolation_spans | 1  | size series              | how far beyond its sizes the heap-size line is used |

# One chi-square test per dataset: an adequate baseline is sent on to the candidates 1 time in
# 100. Strict because what follows names a physical cause; the candidate step then guards again
# (decisive evidence AND better held-out predictions).
discrepancy_p: 0.01

# Descriptive only (the decision rests on the chi-square): |z| > 3 happens by chance with
# probability 0.0027 per measurement, so a flag list of a dozen adequate measurements is empty 97
# times in 100.
flag_z: 3.0

# Jeffreys' "decisive" evidence, a Bayes factor above 100 (Kass and Raftery's "very strong",
# 2 ln BF > 10, is log10 BF > 2.17). The Bayes factor already pays for the extra parameter
# (log10 of the share of its range the data allow), so no further penalty is added. Also the margin
# by which the best candidate must beat the runner-up to be named rather than "not separated".
decisive_log10_bayes: 2.0

# The fitted candidate must predict the measurements held out of its fit better than the baseline:
# the rms of their standardised residuals must fall by a third (the mean square by 2.25). A correct
# candidate has a held-out rms near 1, so this asks for a held-out condition where the baseline is
# off by more than about one noise unit; a candidate that does not move the held-out quantities
# predicts what the baseline does, gain 1.
min_heldout_gain: 1.5

# Level of the fitted parameter's interval: -2 ln L within chi2_1(0.95) = 3.84 of its minimum.
confidence: 0.95

# A change counts when it exceeds one unit of the combined noise (measurement and seed-to-seed):
# a candidate "moves" a measurement when its surrogate spans more than that over the range (else
# holding that setting out leaves nothing to predict), and a proposed measurement is recommended
# only if it separates the two leading candidates by at least that much (else it would not decide).
min_noise_units: 1.0

# A candidate is testable only where its fit to the other conditions says something about its
# parameter: held out, a condition it moves must be predicted from a posterior whose sd is at most
# 0.7 of the prior's (uniform over the range: sd = range / sqrt(12)), i.e. a posterior variance at
# most half the prior's: the other conditions carry at least as much information as the range
# itself. Otherwise the prediction is the prior's, and how good it looks depends on the range
# chosen, not on the data (a range narrowed around the truth would pass, a wide one fail).
max_prior_sd_ratio: 0.7

# The heap-size line m(N) = m_inf + b N^(-1/3) (post/finite_size.py) is fitted over the simulated
# sizes. It is used to move the measurements to the measured heaps' size only where that size lies
# at most one span of the series (in N^(-1/3)) beyond it; farther (a laboratory heap of unstated
# size: the large-heap limit), how much of the misfit is heap size is not known, and no physical
# cause is named while the series still moves the misfit towards the measurements.
max_extrapolation_spans: 1.0

# Standard uncertainty of one instrument reading, per observable, in the observable's base unit
# (m, deg, 1): the noise `synthesize` adds to a synthetic measured mean, and the expected
# uncertainty of a proposed measurement (next_measurement). Choices, as the paper states none:
measurement_noise:
  rebound_height: 1.0e-3      # m: a rebound read off a 60 fps video on a scale board
  angle_lab: 1.0              # deg: height and diameters read with a ruler
  angle_slicing: 1.0          # deg
  angle_conefit: 1.0          # deg
  heap_height: 1.0e-3         # m
  base_radius: 2.0e-3         # m: the outline's edge is ragged by about a diameter
  sand_fraction_inner: 0.02   # DIP of one photograph (README, DIP on synthetic photographs: within 0.7 points)
  sand_fraction_outer: 0.02
  Cs: 0.03

# Conditions `next_measurement` ranks besides the measured ones: drops of every particle material
# from these release heights (mm), and, where the scale's diagnosis.heap_proposals allows, heaps of
# these rubber volume fractions.
proposals:
  drop_height: [85.0, 170.0, 510.0]
  rubber_fraction: [1.0, 0.25, 0.75]
