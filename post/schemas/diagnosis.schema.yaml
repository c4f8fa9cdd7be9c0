$schema: "https://json-schema.org/draft/2020-12/schema"
title: decks/diagnosis.yaml
description: thresholds of the measured-data diagnosis (post/diagnosis.py)
type: object
additionalProperties: false
required: [discrepancy_p, flag_z, decisive_log10_bayes, min_heldout_gain, confidence, min_noise_units, max_prior_sd_ratio, max_extrapolation_spans, measurement_noise, proposals]
properties:
  discrepancy_p: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: baseline chi-square p-value below which there is a discrepancy}
  flag_z: {type: number, exclusiveMinimum: 0, description: "|z| above which a measurement is listed as not reproduced"}
  decisive_log10_bayes: {type: number, exclusiveMinimum: 0, description: log10 Bayes factor of decisive evidence (also the margin over the runner-up)}
  min_heldout_gain: {type: number, exclusiveMinimum: 1, description: "held-out rms of standardised residuals, baseline over fitted candidate"}
  confidence: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: level of the fitted parameter's interval}
  min_noise_units: {type: number, exclusiveMinimum: 0, description: "a change that counts (moves, next_measurement), in units of the combined noise"}
  max_prior_sd_ratio: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: "a held-out condition the candidate moves is predicted from the others only if their fit narrows the parameter's sd to at most this share of its prior sd (testable)"}
  max_extrapolation_spans: {type: number, exclusiveMinimum: 0, description: "the heap-size line moves the measurements to their heaps' size only within this many spans of the simulated sizes (in N^-1/3); beyond, finite heap size is not separated"}
  measurement_noise:
    type: object
    minProperties: 1
    additionalProperties: {type: number, exclusiveMinimum: 0}
    description: standard uncertainty of one reading per observable, base unit (m, deg, 1)
  proposals:
    type: object
    additionalProperties: false
    required: [drop_height, rubber_fraction]
    properties:
      drop_height: {type: array, items: {type: number, exclusiveMinimum: 0}, description: mm}
      rubber_fraction: {type: array, items: {type: number, minimum: 0, maximum: 1}}
