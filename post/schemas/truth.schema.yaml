$schema: "https://json-schema.org/draft/2020-12/schema"
title: truth file of a planted effect
# Structure and types only; the candidate extensions and the conditions' values are checked
# against post/measured.py (CANDIDATES, CONDITIONS).
type: object
additionalProperties: false
required: [dataset, extension, value, seed]
properties:
  dataset: {type: string, pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]*$"}
  extension: {type: string, description: "a candidate's name, or none"}
  value: {type: [number, "null"], description: "the candidate's parameter; null for none"}
  seed: {type: integer, minimum: 0}
  particles:
    type: integer
    minimum: 10
    description: "particles per synthetic heap (default: the scale's diagnosis.particles); the synthetic file states it as heap_particles"
  conditions:
    type: object
    minProperties: 1
    additionalProperties:
      type: array
      minItems: 1
      uniqueItems: true
      items: {type: [number, string]}
  observables:
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: string}
    description: observables of the synthetic dataset (default post/measured.py DEFAULT_TRUTH_OBSERVABLES)
